// unlit.js - one small unlit shader for everything that helps the eye (grid, axes, arrows,
// boxes, markers): a colour, an opacity and the vertex colours if the geometry has them.
// three.js's own LineBasicMaterial and MeshBasicMaterial are one program per variant (vertex
// colours or not, see-through or not, normals or not), each a long shader that SwiftShader
// takes about 150 ms to compile and prepare under load; this is one short program for all,
// so the first frame waits for two programs (this and the lit one), not six: lines and
// meshes alike, a helper's mesh having its normals taken away (the shader reads none).
import * as THREE from '/vendor/three.module.js';

const vertexShader = `
attribute vec3 color;   // white where the geometry has no colours (defaultAttributeValues)
varying vec3 vColor;
void main() {
  vColor = color;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;

const fragmentShader = `
uniform vec3 uColor;
uniform float uOpacity;
varying vec3 vColor;
void main() { gl_FragColor = vec4(uColor * vColor, uOpacity); }`;

// An unlit material like a LineBasicMaterial or MeshBasicMaterial's options: color,
// opacity, depthTest, depthWrite, side.  Every one is "transparent" (blended), so that
// opaque and see-through helpers share the program; an opacity of 1 blends to the colour.
export function unlitMaterial({ color = 0xffffff, opacity = 1, depthTest = true, depthWrite = true, side = THREE.FrontSide } = {}) {
  const m = new THREE.ShaderMaterial({
    uniforms: { uColor: { value: new THREE.Color(color) }, uOpacity: { value: opacity } },
    vertexShader, fragmentShader, transparent: true, depthTest, depthWrite, side,
  });
  m.defaultAttributeValues = { ...m.defaultAttributeValues, color: [1, 1, 1] };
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
    // The unlit shader reads no normals; a geometry with them would be a program of its own
    // (three.js defines HAS_NORMAL), linked for the first frame beside the lines' one.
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
