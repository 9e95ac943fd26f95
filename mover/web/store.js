// store.js - the one store: what the server last sent, and the view's own settings.  Views
// subscribe and draw from it; nothing else holds state.
const listeners = new Set();

export const store = {
  connected: false,
  welcome: null,
  docs: [],         // the server's "doc" messages, by index
  sources: [],      // "source" messages
  geometry: [],     // decoded geometry frames
  textures: [],     // per doc: per texture index {format, width, height, bytes}
  current: 0,
  status: '',
  statusError: false,
  view: {
    preset: 'three-quarter', wireframe: false, normals: false, sphere: false, box: false, com: false,
    viewpointMarker: true, thresholds: false, forces: true, controls: false, grid: true, axes: true,
  },
  selection: { force: null, global: null, control: null, mapping: null },
  gizmo: 'off',
  frames: 0,
  // The test drive: the server's "drive" message and its latest state frame; the page's own
  // choices (camera, tool, plotted series) and the inputs it holds.
  drive: null,
  state: null,
  driveView: { camera: 'orbit', tool: 'none', explosion: 100000, hud: true, plots: [] },
  history: null,      // { revision, every, steps: [], values: {series: []} } for the plots
  latency: [],        // key press to the first state frame that shows it received, ms (the benchmark)
  latencyDrawn: [],   // ... and to the start of the frame after the one that drew it
};

export function subscribe(fn) { listeners.add(fn); return () => listeners.delete(fn); }

// Changes the store and tells every view what changed ("doc", "geometry", "view", ...).
export function update(what, changes) {
  Object.assign(store, changes || {});
  for (const fn of listeners) fn(what);
}

export function currentDoc() { return store.docs[store.current] || null; }
export function currentGeometry() { return store.geometry[store.current] || null; }

// The named field of a block descriptor ({fields: [...]}).
export function fieldOf(block, name) { return block ? block.fields.find((f) => f.field === name) : undefined; }

// Work for the view's next frame (the HUD's, the timeline's and the drive panel's text while
// the drive plays): run in the animation frame the view draws in (view3d.js), asking for no
// animation frame of its own, so that the page asks for as few as it draws; while one is asked
// for, Chrome holds the stream after each key event (docs/mover.md, "Input latency").  If the
// view has not drawn within FRAME_WORK_MS, at an animation frame of its own.
const FRAME_WORK_MS = 100;
const frameWork = new Set();
let frameWorkTimer = 0;
export function atViewFrame(fn) {
  frameWork.add(fn);
  if (!frameWorkTimer) frameWorkTimer = setTimeout(() => requestAnimationFrame(runFrameWork), FRAME_WORK_MS);
}
export function runFrameWork() {
  clearTimeout(frameWorkTimer);
  frameWorkTimer = 0;
  const fns = [...frameWork];
  frameWork.clear();
  for (const fn of fns) fn();
}
