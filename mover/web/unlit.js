// unlit.js - the helpers' material (grid, axes, arrows, boxes, markers): a colour, an opacity
// and the vertex colours if the geometry has them, drawn with the lit program of the viewer's
// lamp (lighting.js) told to draw unlit (uUnlit).  three.js's own LineBasicMaterial and
// MeshBasicMaterial are one program per variant (vertex colours or not, see-through or not,
// normals or not), each a long shader that SwiftShader takes about 150 ms to compile and
// prepare under load; until the tenth session this was a small shader of its own, a second
// program beside the lit one; now the first frame has one program for all (docs/mover.md,
// "How fast it opens"): lines and meshes alike, a helper's mesh having its normals taken away
// (the unlit branch reads none, and the geometry is uploaded without them).
import * as THREE from '/vendor/three.module.js';
import { vertexShader, lampFragmentShader } from './lighting.js';

// An unlit material like a LineBasicMaterial or MeshBasicMaterial's options: color,
// opacity, depthTest, depthWrite, side.  Every one is "transparent" (blended), so that
// opaque and see-through helpers are drawn in one state; an opacity of 1 blends to the colour.
export function unlitMaterial({ color = 0xffffff, opacity = 1, depthTest = true, depthWrite = true, side = THREE.FrontSide } = {}) {
  const m = new THREE.RawShaderMaterial({
    uniforms: { uUnlit: { value: 1 }, uColor: { value: new THREE.Color(color) }, uOpacity: { value: opacity } },
    vertexShader, fragmentShader: lampFragmentShader, transparent: true, depthTest, depthWrite, side,
  });
  m.defaultAttributeValues = { ...m.defaultAttributeValues, color: [1, 1, 1], normal: [0, 0, 1] };
  return m;
}

// Gives every line and mesh of a three.js helper (GridHelper, AxesHelper, ArrowHelper,
// Box3Helper...) the unlit material with its own colour and settings; returns the object.
export function unlit(object) {
  object.traverse((o) => {
    if (!o.isLine && !o.isMesh) return;
    const m = o.material;
    if (!m || m.isShaderMaterial) return;
    const u = unlitMaterial({ color: m.color, opacity: m.opacity, depthTest: m.depthTest, depthWrite: m.depthWrite, side: m.side });
    // An opaque helper that is depth-tested (the ground grid, the axes) is drawn without
    // blending (the same program, and the same pixels as blending at an opacity of 1, without
    // reading back what is under it: with SwiftShader a ground grid across the view costs as
    // much as a frame's other pixels).  One drawn over everything (depthTest false: the force
    // arrows, their origin boxes, the markers) blends, opaque or not, so that it and the
    // see-through ones (the ghost arrows) are drawn in one state: SwiftShader compiles the
    // draw routines of a program once for each depth test and blending it is drawn with, and
    // each is one more for the first frame to wait for (view3d.js, warmUp).
    if (!m.transparent && m.opacity >= 1 && m.depthTest) u.blending = THREE.NoBlending;
    // A line is drawn without culling, as the object is (its material is two-sided): culling
    // means nothing to a line, and the depth-tested opaque lines (grid, axes) are then drawn
    // in the very state of the object, routines and all.
    if (o.isLine) u.side = THREE.DoubleSide;
    // The unlit branch reads no normals (and uploading a helper's would be for nothing).
    if (o.isMesh && o.geometry?.hasAttribute('normal')) o.geometry.deleteAttribute('normal');
    m.dispose();
    o.material = u;
  });
  return object;
}

// The colour and opacity of a helper made unlit (its lines' and meshes' first material).
export function setUnlitColor(object, color, opacity) {
  object.traverse((o) => {
    if (!o.material?.uniforms?.uColor) return;
    if (color !== undefined) o.material.uniforms.uColor.value.set(color);
    if (opacity !== undefined) o.material.uniforms.uOpacity.value = opacity;
  });
}
