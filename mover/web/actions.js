// actions.js - every request the page makes: the page never changes a document itself, it
// asks the server and draws what comes back.
import { request } from './connection.js';
import { store, update } from './store.js';
import { S } from './strings.js';

function report(p, ok) {
  return p.then((m) => { if (ok) update('status', { status: ok(m), statusError: false }); return m; })
    .catch((e) => { update('status', { status: S.errors.prefix + e.message, statusError: true }); throw e; });
}

export const edit = (edits) => report(request({ type: 'edit', doc: store.current, edits }));

export const setField = (block, name, field, args, occurrence) =>
  edit([{ op: 'set', block, name: name ?? null, field, args, ...(occurrence !== undefined ? { occurrence } : {}) }]);

export const removeField = (block, name, field, occurrence) =>
  edit([{ op: 'remove', block, name: name ?? null, field, ...(occurrence !== undefined ? { occurrence } : {}) }]);

export const addBlock = (block, name, fields) => edit([{ op: 'add_block', block, name, fields }]);
export const removeBlock = (block, name) => edit([{ op: 'remove_block', block, name }]);

export const undo = () => report(request({ type: 'undo', doc: store.current }));
export const redo = () => report(request({ type: 'redo', doc: store.current }));
export const save = (overwrite = false) =>
  report(request({ type: 'save', doc: store.current, overwrite }), (m) => S.saved(m.path));
export const saveAs = (name) => report(request({ type: 'save_as', doc: store.current, name }), (m) => S.saved(m.path));
export const reload = () => report(request({ type: 'reload', doc: store.current }));
export const info = () => request({ type: 'info', doc: store.current });

// A name not yet taken among `taken`: base, base_2, base_3 ...
export function freshName(base, taken) {
  const names = new Set(taken);
  if (!names.has(base)) return base;
  for (let i = 2; ; i++) if (!names.has(`${base}_${i}`)) return `${base}_${i}`;
}

// The fields a block's copy is written with: every field the file gives, from the server's
// SI values (the unbounded ones, null, are left out: they are the defaults).
export function copyFields(block) {
  return block.fields
    .filter((f) => f.given && !(Array.isArray(f.value) && f.value.some((v) => v === null)))
    .map((f) => ({ field: f.field, args: Array.isArray(f.value) ? f.value : [f.value] }));
}

// ---- the test drive (docs/mover-protocol.md, "The test drive") ----
const quiet = (p) => p.catch((e) => { update('status', { status: S.errors.prefix + e.message, statusError: true }); throw e; });
export const drive = {
  setup: (changes) => quiet(request({ type: 'drive', ...changes })),
  play: (speed) => quiet(request({ type: 'play', ...(speed ? { speed } : {}) })),
  pause: () => quiet(request({ type: 'pause' })),
  step: (n = 1) => quiet(request({ type: 'step', n })),
  reset: () => quiet(request({ type: 'reset' })),
  speed: (speed) => quiet(request({ type: 'speed', speed })),
  seek: (step) => quiet(request({ type: 'seek', step })),
  // A control's pose: translation and/or rotation (SI: metres, radians).
  control: (object, control, pose) => request({ type: 'set_control', object, control, ...pose }),
  state: (object, parts) => quiet(request({ type: 'set_state', object, ...parts })),
  kinematic: (object, on) => quiet(request({ type: 'kinematic', object, on })),
  grab: (object, point, target) => quiet(request({ type: 'grab', object, point, target })),
  drag: (object, target) => request({ type: 'drag', object, target }),
  release: (object) => quiet(request({ type: 'release', object })),
  explode: (origin, magnitude) => quiet(request({ type: 'explode', origin, magnitude })),
  addObject: (doc, extra) => quiet(request({ type: 'add_object', doc, ...extra })),
  removeAll: () => quiet(request({ type: 'remove_object', all: true })),
  place: (object, parts) => quiet(request({ type: 'place_object', object, ...parts })),
  examples: () => request({ type: 'examples' }),
  openExample: (name) => quiet(request({ type: 'open_example', name })),
  setInitial: (object = 0) => report(request({ type: 'set_initial', object }), () => S.drive.initialSet),
  subscribe: (opts) => request({ type: 'subscribe', rate: 60, precision: 64, ...opts }),
  history: (from, every, objects = [0]) => request({ type: 'history', from, every, objects }),
  exportAs: (format, every) => quiet(request({ type: 'export', format, every })),
};
