// controls_input.js - the driven object's controls (defcontrol) moved by the keyboard (the
// default bindings of docs/mover.md, rebindable, kept in this browser's localStorage and never
// in the file), by a gamepad (the Gamepad API: its axes through the controls' ranges) and by
// the on-screen sliders.  The page holds the pose it asks for and sends it; the server clamps
// it into the control's range and the HUD shows when it did.
import { store, update, subscribe } from './store.js';
import { drive } from './actions.js';

// The six axes of a control: its translation along X, Y, Z and its rotation roll, yaw, pitch.
export const AXES = ['t0', 't1', 't2', 'r0', 'r1', 'r2'];
export const AXIS_NAMES = { t0: 'x', t1: 'y', t2: 'z', r0: 'roll', r1: 'yaw', r2: 'pitch' };
// Key pairs (increase, decrease) offered to each axis, in order, as controls ask for them.
const KEY_POOL = {
  r2: [['ArrowDown', 'ArrowUp'], ['KeyK', 'KeyI']],     // pitch: pull back (down) raises the nose
  r0: [['ArrowRight', 'ArrowLeft'], ['KeyL', 'KeyJ']],  // roll: right
  r1: [['KeyQ', 'KeyE'], ['KeyU', 'KeyO']],             // yaw: left pedal, nose left
  t0: [['KeyW', 'KeyS'], ['KeyT', 'KeyG']],             // a throttle: forward
  t1: [['KeyR', 'KeyF'], ['KeyY', 'KeyH']],
  t2: [['KeyD', 'KeyA'], ['KeyN', 'KeyB']],
};
// Gamepad axes (the standard mapping): 0 left stick x, 1 left stick y, 2 right stick x, 3 right y.
const PAD_DEFAULTS = [{ axis: 'r0', sign: 1 }, { axis: 'r2', sign: 1 }, { axis: 'r1', sign: -1 }, { axis: 't0', sign: -1 }];
// A held key moves its axis through the whole range in this many seconds, and up to this far
// past its end (so that a control held past its range is seen to be clamped).
const SWEEP_S = 1.0;
const OVERSHOOT = 0.25;
const STORAGE = 'offc-mover-bindings';
const PAD_LOOK_MS = 250;

const input = {
  controls: [],      // per control of the driven object: {name, neutral[6], lower[6], upper[6]}
  desired: [],       // per control: the pose asked for, 6 numbers
  sent: [],          // per control: the pose last sent
  held: new Map(),   // key code -> {c, axis, dir}
  fromSlider: [],    // per control and axis: set by a slider or a held gamepad axis (no spring back)
  bindings: [],      // {c, axis, plus, minus}
  pad: [],           // {index, c, axis, sign}
  padId: null,
  padLast: [],       // per gamepad axis: its value when last polled (0 at rest)
  capture: null,     // a binding waiting for its key: {binding, which}
  revision: -1,
  generation: 0,     // counts the times the bindings were made anew (the panel's buttons hold them)
  last: 0,          // the last animation frame's time, 0 when none runs
  frameAsked: false, // an animation frame asked for (wantFrames)
  latencyWait: [],   // [{id, t0}] inputs sent from a key press, waiting for a frame showing them
  drawWait: [],      // their key presses' times, once a state showing them came, till it is drawn
};
export { input };

const span = (c, k) => c.upper[k] - c.lower[k];
const movable = (c, k) => Number.isFinite(c.lower[k]) && Number.isFinite(c.upper[k]) && span(c, k) > 0;

function fromDrive() {
  const d = store.drive;
  const o = d?.objects?.[0];
  input.controls = (o?.controls || []).map((c) => ({
    name: c.name,
    neutral: [...c.translation, ...c.rotation],
    lower: [...c.translation_lower, ...c.rotation_lower].map((v) => v ?? -Infinity),
    upper: [...c.translation_upper, ...c.rotation_upper].map((v) => v ?? Infinity),
  }));
  input.desired = input.controls.map((c) => [...c.neutral]);
  input.sent = input.controls.map((c) => [...c.neutral]);
  input.fromSlider = input.controls.map(() => [false, false, false, false, false, false]);
  input.bindings = loadBindings() || defaultBindings();
  input.pad = defaultPad();
  input.generation++;
}

// The default keys: each movable axis of each control, in order, takes the next pair its pool
// offers (the jet: the stick's roll and pitch on the arrows, the throttle on W/S, the pedals on
// Q/E).
export function defaultBindings() {
  const used = Object.fromEntries(AXES.map((a) => [a, 0]));
  const out = [];
  input.controls.forEach((c, ci) => AXES.forEach((axis, k) => {
    if (!movable(c, k)) return;
    const pair = KEY_POOL[axis][used[axis]++] || [null, null];
    out.push({ c: c.name, axis, plus: pair[0], minus: pair[1] });
  }));
  return out;
}

function defaultPad() {
  const out = [];
  PAD_DEFAULTS.forEach((p, index) => {
    const ci = input.controls.findIndex((c) => movable(c, AXES.indexOf(p.axis)));
    if (ci >= 0) out.push({ index, c: input.controls[ci].name, axis: p.axis, sign: p.sign });
  });
  return out;
}

function storageKey() {
  const d = store.drive;
  return `${STORAGE}:${store.docs[d?.doc]?.path || ''}:${input.controls.map((c) => c.name).join(',')}`;
}

function loadBindings() {
  try {
    const v = JSON.parse(localStorage.getItem(storageKey()) || 'null');
    return Array.isArray(v) ? v : null;
  } catch { return null; }
}

export function saveBindings() {
  try { localStorage.setItem(storageKey(), JSON.stringify(input.bindings)); } catch { /* private mode */ }
  update('bindings');
}

export function resetBindings() {
  input.bindings = defaultBindings();
  input.generation++;
  try { localStorage.removeItem(storageKey()); } catch { /* private mode */ }
  update('bindings');
}

// The next key pressed becomes this binding's (which: 'plus' or 'minus').
export function rebind(binding, which) { input.capture = { binding, which }; update('bindings'); }

const controlIndex = (name) => input.controls.findIndex((c) => c.name === name);

// A slider (or a script) sets an axis; it stays where it is put.
export function setAxis(name, axis, value) {
  const ci = controlIndex(name), k = AXES.indexOf(axis);
  if (ci < 0 || k < 0) return;
  input.desired[ci][k] = value;
  input.fromSlider[ci][k] = true;
  flush(false);
}

// Sends every control whose asked-for pose changed.  Returns the request ids sent.
function flush(fromKey, t0) {
  const ids = [];
  input.controls.forEach((c, ci) => {
    const want = input.desired[ci];
    if (want.every((v, k) => v === input.sent[ci][k])) return;
    input.sent[ci] = [...want];
    const p = drive.control(0, c.name, { translation: want.slice(0, 3), rotation: want.slice(3) });
    p.catch(() => {});
    if (fromKey && p.id) input.latencyWait.push({ id: p.id, t0 });
    ids.push(p.id);
  });
  return ids;
}

function typing(e) { return e.target instanceof Element && e.target.closest('input, textarea, select, [contenteditable]'); }

function keyDown(e) {
  if (input.capture) {
    const { binding, which } = input.capture;
    input.capture = null;
    if (e.code !== 'Escape') binding[which] = e.code;
    saveBindings();
    e.preventDefault();
    return;
  }
  if (typing(e) || e.repeat || !store.drive) return;
  for (const b of input.bindings) {
    const dir = b.plus === e.code ? 1 : b.minus === e.code ? -1 : 0;
    if (!dir) continue;
    const ci = controlIndex(b.c), k = AXES.indexOf(b.axis);
    if (ci < 0) continue;
    input.held.set(e.code, { ci, k, dir, since: performance.now() });
    input.fromSlider[ci][k] = false;
    // A first nudge at once, so that a key press shows in the next frame (a tenth of the sweep).
    nudge(ci, k, dir, 0.1 * SWEEP_S);
    e.preventDefault();
  }
  flush(true, e.timeStamp || performance.now());
  // The held key's frames start after this task, not from it: a main frame asked for while a
  // key event is handled makes Chrome hold the page's network tasks, the state frame that
  // answers this key among them, until that frame has run (docs/mover.md, "Input latency").
  if (input.held.size) setTimeout(wantFrames, 0);
}

function keyUp(e) {
  if (!input.held.has(e.code)) return;
  input.held.delete(e.code);
  e.preventDefault();
}

function nudge(ci, k, dir, seconds) {
  const c = input.controls[ci];
  const s = span(c, k);
  const lo = c.lower[k] - OVERSHOOT * s, hi = c.upper[k] + OVERSHOOT * s;
  const v = input.desired[ci][k] + (dir * s * seconds) / SWEEP_S;
  input.desired[ci][k] = Math.min(hi, Math.max(lo, v));
}

// Each animation frame: held keys move their axes; a released rotation springs back to
// neutral (a stick, pedals); a released translation stays (a throttle); a gamepad's axes set
// theirs through the ranges.
// They run only while there is something to move: a key held, an axis springing back, a
// gamepad connected; an animation frame asked for at every display frame whatever the page
// does would hold the stream back after every key (wantFrames).
function frame(now) {
  input.frameAsked = false;
  const dt = input.last ? Math.min(0.1, Math.max(0, now - input.last) / 1000) : 0;
  input.last = now;
  if (store.drive && input.controls.length) {
    const heldAxes = new Set();
    for (const h of input.held.values()) {
      nudge(h.ci, h.k, h.dir, dt);
      heldAxes.add(`${h.ci}:${h.k}`);
    }
    input.controls.forEach((c, ci) => {
      for (let k = 3; k < 6; k++) {
        if (heldAxes.has(`${ci}:${k}`) || input.fromSlider[ci][k] || !movable(c, k)) continue;
        const n = c.neutral[k], v = input.desired[ci][k];
        if (v === n) continue;
        const step = (span(c, k) * dt) / (0.5 * SWEEP_S);
        input.desired[ci][k] = Math.abs(v - n) <= step ? n : v - Math.sign(v - n) * step;
      }
    });
    pollPad();
    flush(false);
  }
  if (moving()) wantFrames();
  else input.last = 0;
}

// Whether the next animation frame has anything to move.
function moving() {
  if (!store.drive || !input.controls.length) return false;
  if (input.held.size || input.padId !== null) return true;
  return input.controls.some((c, ci) => {
    for (let k = 3; k < 6; k++)
      if (!input.fromSlider[ci][k] && movable(c, k) && input.desired[ci][k] !== c.neutral[k]) return true;
    return false;
  });
}

function wantFrames() {
  if (input.frameAsked) return;
  input.frameAsked = true;
  if (!input.last) input.last = performance.now();
  requestAnimationFrame(frame);
}

function pollPad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  const pad = Array.from(pads || []).find((p) => p && p.connected);
  const id = pad ? pad.id : null;
  if (id !== input.padId) { input.padId = id; update('bindings'); }
  if (!pad) { input.padLast = []; return; }
  for (const m of input.pad) {
    const a = pad.axes[m.index];
    if (a === undefined) continue;
    const v = Math.abs(a) < 0.05 ? 0 : a * m.sign;
    // An axis sets its control when it moves: a gamepad left at rest does not hold the keys'
    // and the sliders' poses back.
    if (v === (input.padLast[m.index] ?? 0)) continue;
    input.padLast[m.index] = v;
    const ci = controlIndex(m.c), k = AXES.indexOf(m.axis);
    if (ci < 0) continue;
    const c = input.controls[ci];
    input.fromSlider[ci][k] = v !== 0; // held off its rest by the pad: no spring back
    // Rotations about neutral (each half of the stick to its end of the range); translations
    // over the whole range (a throttle lever from idle to full).
    input.desired[ci][k] = k >= 3
      ? (v >= 0 ? c.neutral[k] + v * (c.upper[k] - c.neutral[k]) : c.neutral[k] + v * (c.neutral[k] - c.lower[k]))
      : c.lower[k] + ((v + 1) / 2) * span(c, k);
  }
}

// The view drew the latest state: the key presses it shows are on the screen once that frame
// has gone, at the start of the next one (the benchmark's "drawn").
export function stateDrawn() {
  if (!input.drawWait.length) return;
  const waits = input.drawWait;
  input.drawWait = [];
  requestAnimationFrame(() => { const t = performance.now(); for (const t0 of waits) store.latencyDrawn.push(t - t0); });
}

export function controlsInput() {
  window.addEventListener('keydown', keyDown);
  window.addEventListener('keyup', keyUp);
  window.addEventListener('blur', () => input.held.clear());
  // A gamepad is polled at every animation frame while one is connected (pollPad); one that
  // comes is seen by its event, or within PAD_LOOK_MS (a timer asks for no frame).
  window.addEventListener('gamepadconnected', () => wantFrames());
  setInterval(() => {
    if (input.frameAsked || input.padId !== null || !navigator.getGamepads) return;
    if (Array.from(navigator.getGamepads() || []).some((p) => p && p.connected)) wantFrames();
  }, PAD_LOOK_MS);
  subscribe((what) => {
    if (what === 'drive' && store.drive && store.drive.revision !== input.revision) {
      input.revision = store.drive.revision;
      fromDrive();
      update('bindings');
      wantFrames(); // a gamepad connected before the drive, the axes' spring back
    }
    if (what === 'state' && input.latencyWait.length) {
      const f = store.state;
      const done = input.latencyWait.filter((w) => f.inputId >= w.id);
      input.latencyWait = input.latencyWait.filter((w) => f.inputId < w.id);
      for (const w of done) { store.latency.push(f.received - w.t0); input.drawWait.push(w.t0); }
    }
  });
  wantFrames();
}
