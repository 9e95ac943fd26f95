// view3d.js - the 3-D view: a scene, a renderer, a camera with orbit controls, the camera
// presets (front, side, top, three-quarter, the object's own viewpoint), rendering on demand.
// The object's frame is the scene's: X forward (nose), Y up, Z lateral (right wing).
import * as THREE from '/vendor/three.module.js';
import { OrbitControls } from '/vendor/addons/controls/OrbitControls.js';
import { C } from './colors.js';
import { store, subscribe, currentDoc, runFrameWork } from './store.js';
import { sharedUniforms, updateLamp, litMaterial } from './lighting.js';
import { unlit } from './unlit.js';

// Colours are the file's and the lighting equation's numbers as they are: no conversion.
THREE.ColorManagement.enabled = false;

// While the drive plays on a software renderer (SwiftShader, llvmpipe: WebGL drawn on the CPU),
// the view's drawing buffer has this scale of its size on the page, stretched to fill it; paused,
// stepped or sought it is drawn at full size again (docs/mover.md, "Input latency").  A GPU
// always draws at full size.
export const SOFTWARE_PLAYING_SCALE = 0.5;

// Whether a WebGL context is drawn on the CPU, from its renderer's name (the unmasked one where
// the browser masks it): read once, when the view is made.
export function softwareRenderer(gl) {
  const soft = (name) => /swiftshader|llvmpipe|softpipe|software rasterizer|microsoft basic render/i.test(String(name || ''));
  try {
    const plain = gl.getParameter(gl.RENDERER);
    if (soft(plain)) return true;
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    return !!ext && soft(gl.getParameter(ext.UNMASKED_RENDERER_WEBGL));
  } catch {
    return false;
  }
}

export class View3D {
  constructor(container) {
    this.container = container;
    // The context boot.js made while the bundle loaded, when it could (else none is made now).
    const boot = window.moverBoot;
    const early = boot?.gl ? { canvas: boot.canvas, context: boot.gl } : {};
    if (boot) boot.taken = true;
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true, ...early });
    // The lighting equation's values go to the screen as they are: no colour management.
    performance.mark('mover:renderer');
    this.renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
    this.renderer.toneMapping = THREE.NoToneMapping;
    this.renderer.setPixelRatio(1);
    this.software = softwareRenderer(this.renderer.getContext());
    this.playing = false;
    this.renderer.setClearColor(C.background, 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 1e5);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());
    this.root = new THREE.Group();      // the object, in its own frame (identity here)
    this.scene.add(this.root);
    this.radius = 10;
    this.center = new THREE.Vector3();
    this.needsRender = true;
    this.onRender = [];
    this.beforeRender = [];  // the drive's cameras
    this.cockpit = false;    // the drive's cockpit camera: inside the hull, as the viewpoint preset
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();   // the canvas at its size before the warm-up (main.js), which then draws into it
    this.warmPrograms = 0;
    // An animation frame only when one is wanted, never one at every display frame: while a
    // main frame is requested, Chrome holds the page's network tasks (the drive's stream)
    // after each key event until that frame has run (docs/mover.md, "Input latency").
    this.frameAsked = false;
    this.inRender = false;
    this.frameTime = 0; // the last animation frame's time (its display frame's start)
    this.requestRender();
    subscribe((what) => { if (what === 'view' || what === 'doc' || what === 'geometry') this.requestRender(); });
  }

  requestRender() {
    this.needsRender = true;
    // Asked while a frame is drawn: at its end, if it is still wanted then (drive_view.js's
    // follow() takes back the orbit controls' own ask).
    if (this.frameAsked || this.inRender) return;
    this.frameAsked = true;
    requestAnimationFrame((t) => { this.frameAsked = false; this.frameTime = t; if (this.needsRender) this.render(); });
  }

  // The programs every frame draws with, the lit shader (lighting.js) and the helpers'
  // (unlit.js), linked and drawn once, on one pixel, as soon as the renderer is made (main.js
  // calls this before it builds the other views): SwiftShader compiles a program when it is
  // linked, and the draw routines of each state it is drawn with (its depth test and its
  // blending; the primitive, lines or triangles, costs next to nothing) when it is first
  // drawn so, in the browser's GPU process, and the first frame would wait for all of them.
  // The page's thread waits only for the links (three.js reads each program's uniforms
  // before its first draw, so both are linked before either is drawn); the draws are then
  // sent to the GPU process and submitted at once (flush: ANGLE would otherwise hold them
  // until the first frame's own), so it compiles their routines while this thread builds the
  // views and the object.  Drawn in the scene itself with a lamp of the drive's shape
  // (drive_view.js: one directional light and an ambient one, which three.js keys a program
  // by, even a ShaderMaterial's), in every state the first frame draws in: the lit object
  // (depth-tested, opaque), depth-tested opaque helpers (grid, axes: lines and triangles) and
  // the helpers drawn over everything (force arrows, boxes, markers: blended, unlit.js), so
  // the first frame finds every program linked and every routine built
  // (tests/browser/mover.test.mjs).  warmPrograms: how many programs there are after it.
  warmUp() {
    const tri = new THREE.BufferGeometry()
      .setAttribute('position', new THREE.BufferAttribute(new Float32Array([-1, -1, -2, 1, -1, -2, 0, 1, -2]), 3))
      .setAttribute('normal', new THREE.BufferAttribute(new Int16Array([0, 0, 32767, 0, 0, 32767, 0, 0, 32767]), 3, true));
    const lit = new THREE.Mesh(tri, litMaterial(null, null, [], null));
    lit.frustumCulled = false;
    const warm = new THREE.Group();
    warm.add(lit, unlit(new THREE.AxesHelper(1)));
    for (const depthTest of [true, false]) {
      const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, -1), new THREE.Vector3(0, 0, -1));
      const box = new THREE.Box3Helper(new THREE.Box3(new THREE.Vector3(-1, -1, -3), new THREE.Vector3(1, 1, -2)));
      for (const m of [arrow.line.material, arrow.cone.material, box.material]) m.depthTest = depthTest;
      warm.add(unlit(arrow), unlit(box));
    }
    // The drive's lamp's shape, while the drive view has not put its own in the scene.
    const lamp = this.scene.getObjectsByProperty('isLight', true).length === 0;
    if (lamp) warm.add(new THREE.AmbientLight(0xffffff, 0.6), new THREE.DirectionalLight(0xffffff, 1.0));
    this.scene.add(warm);
    const camera = new THREE.PerspectiveCamera(45, 1, 0.1, 10);
    const r = this.renderer;
    // Every program linked and its uniforms read (the only waits) before any is drawn with.
    r.compile(this.scene, camera);
    for (const p of r.info.programs) { p.getUniforms(); p.getAttributes(); }
    // On one pixel, and not cleared (a clear of part of the canvas is a draw of ANGLE's own,
    // with routines of its own that no frame uses).
    r.setScissorTest(true);
    r.setScissor(0, 0, 1, 1);
    r.autoClear = false;
    r.render(this.scene, camera);
    r.autoClear = true;
    r.setScissorTest(false);
    r.getContext().flush();
    this.scene.remove(warm);
    warm.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    this.warmPrograms = r.info.programs.length;
    performance.mark('mover:warm');
  }

  // The drive plays or stops: on a software renderer the drawing buffer shrinks to
  // SOFTWARE_PLAYING_SCALE of the view while it plays and is full size again when it stops.
  setPlaying(on) {
    on = !!on;
    if (on === this.playing) return;
    this.playing = on;
    const ratio = on && this.software ? SOFTWARE_PLAYING_SCALE : 1;
    if (ratio === this.renderer.getPixelRatio()) return;
    this.renderer.setPixelRatio(ratio);
    this.resize();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  // Frames the object: its bounding sphere fills the view.
  setBounds(center, radius) {
    this.center.copy(center);
    this.radius = Math.max(radius, 1e-3);
    this.camera.near = this.radius / 1000;
    this.camera.far = this.radius * 1000;
    this.camera.updateProjectionMatrix();
  }

  preset(name) {
    const d = this.radius / Math.sin((this.camera.fov * Math.PI) / 360) * 1.1;
    // Where the object is now (a drive moves it; before one it is at its file's location).
    this.root.updateMatrixWorld(true);
    const c = this.center.clone().applyMatrix4(this.root.matrixWorld);
    const cam = this.camera;
    this.controls.enabled = true;
    cam.up.set(0, 1, 0);
    if (name === 'viewpoint') {
      // The object's own viewpoint (setviewpoint), looking along its +X with its +Y up.
      const doc = currentDoc();
      const vp = doc?.physics?.fields.find((f) => f.field === 'setviewpoint')?.value || [0, 0, 0];
      cam.near = Math.min(0.01, this.radius / 1000);
      cam.updateProjectionMatrix();
      cam.position.set(vp[0], vp[1], vp[2]).applyMatrix4(this.root.matrixWorld);
      this.controls.target.set(vp[0] + 1, vp[1], vp[2]).applyMatrix4(this.root.matrixWorld);
      cam.up.set(0, 1, 0).applyQuaternion(this.root.quaternion);
      cam.lookAt(this.controls.target);
      this.controls.enabled = false;  // orbiting would leave the viewpoint
    } else {
      cam.near = this.radius / 1000;
      cam.updateProjectionMatrix();
      const dirs = { front: [1, 0, 0], side: [0, 0, 1], top: [0, 1, 0], 'three-quarter': [1, 0.6, 1] };
      const v = new THREE.Vector3(...(dirs[name] || dirs['three-quarter'])).normalize();
      if (name === 'top') cam.up.set(1, 0, 0); // nose up the screen, right wing to the right
      cam.position.copy(c).addScaledVector(v, d);
      this.controls.target.copy(c);
      cam.lookAt(c);
    }
    this.controls.update();
    this.requestRender();
  }

  render() {
    this.needsRender = false;
    this.inRender = true;
    try { this.draw(); } finally { this.inRender = false; }
    if (this.needsRender) this.requestRender();
  }

  draw() {
    runFrameWork();
    for (const fn of this.beforeRender) fn();
    // The viewer in the object's frame, for the lighting (the object is at the origin).
    this.root.updateMatrixWorld();
    const inv = this.root.matrixWorld.clone().invert();
    sharedUniforms.uEye.value.copy(this.camera.position).applyMatrix4(inv);
    const toward = new THREE.Vector3(0, 0, 1).transformDirection(this.camera.matrixWorld);
    sharedUniforms.uViewDir.value.copy(toward).transformDirection(inv);
    // From the object's own viewpoint the eye is usually inside the hull (a pilot under the
    // canopy): the faces turned away from it are not drawn there, so it sees out (docs/mover.md).
    const side = store.view.preset === 'viewpoint' || this.cockpit ? THREE.FrontSide : THREE.DoubleSide;
    this.root.traverse((o) => {
      if (o.name !== 'object') return;
      for (const m of Array.isArray(o.material) ? o.material : [o.material]) {
        if (m.uniforms) updateLamp(m);
        m.side = side;
      }
    });
    if (!store.frames) performance.mark('mover:first-render');
    this.renderer.render(this.scene, this.camera);
    for (const fn of this.onRender) fn();
    // Counted, not written into the page: an attribute set on every frame would make the
    // browser recompute the view's styles on every frame.
    store.frames++;
  }
}
