// connection.js - the connection to the server: requests with ids answered by promises, and
// every message the server sends put into the store.  The WebSocket itself is in a worker
// (socket_worker.js, started by boot.js), which decodes the binary frames and posts every
// message here; a state frame is also in the shared buffer (shared_state.js), read at each
// animation frame, so that it is in the store at the page's next frame even while Chrome holds
// the page's posted messages after a key event (docs/mover.md, "Input latency").
import { store, update, inFrame } from './store.js';
import { decodeState, decodeGeometry } from './frames.js';
import { makeShared, readState } from './shared_state.js';
import { S } from './strings.js';
import { fetchGeometries, stateCame } from './geometry_fetch.js';

let worker = null;
let boot = null;
let nextId = 1;
const pending = new Map();
let isOpen = false, isClosed = false, url = '';
let shared = null;
let handled = 0;      // messages handled that a shared state must not overtake (shared_state.js)
let lastState = 0;    // the worker's number of the newest state put in the store
// The input changes the worker saw (its k, the frame's input id, the arrival on this page's
// clock), the newest last: when the first frame carrying each input arrived.
const inputs = [];
let lastK = 0;

// Worker times (performance.timeOrigin + now) on this page's performance.now() clock.
const local = (at) => at - performance.timeOrigin;

export function connect() {
  // boot.js has started the socket's worker, on whose socket the server greeted the page (its
  // hello, id 0), while the bundle loaded; what the worker posted meanwhile is handled after
  // this module's caller has run, when every view listens.
  boot = window.moverBoot;
  if (!boot || boot.failed) return Promise.reject(new Error(S.disconnected));
  worker = boot.worker;
  const welcome = new Promise((resolve, reject) => pending.set(0, { resolve, reject }));
  queueMicrotask(() => {
    const queued = boot.queued;
    boot.queued = null;
    worker.onmessage = (ev) => receive(ev.data);
    // The worker's script failing before its socket opened is a connection that never was; an
    // error after it is reported by the browser as any script's.
    worker.onerror = () => { if (!isOpen) closed(); };
    for (const m of queued) receive(m);
    if (boot.failed) closed();
  });
  // The shared state, first of each animation frame (connect() runs before the views ask for
  // theirs, and each asks again in its own: so the state is in the store before they draw).
  const poll = () => { if (shared) inFrame(take); requestAnimationFrame(poll); };
  requestAnimationFrame(poll);
  return welcome;
}

// Sends a request; resolves with its reply (or its welcome), rejects with its error.
export function request(msg) {
  const id = nextId++;
  const p = new Promise((resolve, reject) => {
    if (isClosed) { reject(new Error(S.disconnected)); return; }
    pending.set(id, { resolve, reject });
    worker.postMessage({ t: 'send', data: JSON.stringify({ v: 2, id, ...msg }) });
  });
  p.id = id;
  return p;
}

// For scripts and the tests: the socket's address, whether states come through the shared
// buffer, and whether it is open.
export function connection() { return { url, shared: !!shared, open: isOpen, closed: isClosed, lastState }; }

// For the tests: the state in the shared buffer, as the page would take it next (or null).
export function peekShared() {
  if (!shared) return null;
  const seen = shared.seen;
  shared.seen = -1;
  const s = readState(shared, 0, Infinity);
  shared.seen = seen;
  if (!s) return null;
  const f = decodeState(s.buf);
  return { n: s.n, step: f.step, playing: f.playing, inputId: f.inputId, at: local(s.at) };
}

// When the first state frame carrying input `id` (or a later one) reached the worker, on this
// page's clock, if after `since`.
export function inputArrival(id, since) {
  for (const [, x, t] of inputs) if (x >= id && t >= since) return t;
  return undefined;
}

function noteInput(k, id, at) {
  if (k <= lastK) return;
  lastK = k;
  inputs.push([k, id, local(at)]);
  if (inputs.length > 64) inputs.splice(0, inputs.length - 64);
}

function settle(m) {
  const p = pending.get(m.id);
  if (!p) return;
  pending.delete(m.id);
  if (m.type === 'error') { const e = new Error(m.message); e.code = m.code; p.reject(e); } else p.resolve(m);
}

function closed() {
  if (isClosed) return;
  isOpen = false;
  isClosed = true;
  update('connection', { connected: false, status: S.disconnected, statusError: true });
  for (const [, p] of pending) p.reject(new Error(S.disconnected));
  pending.clear();
}

// A state frame into the store, once: f.received is when it reached the worker, f.seen when
// it reached this thread (both on this page's clock).
function putState(buf, n, at, how) {
  const seen = performance.now();
  const stored = n > lastState;
  if (store.arrivals) store.arrivals.push({ n, at: local(at), seen, how, stored });
  if (!stored) return;
  lastState = n;
  const f = decodeState(buf);
  f.received = local(at);
  f.seen = seen;
  f.how = how;
  update('state', { state: f });
}

// The newest state from the shared buffer, when it is newer than the store's.
function take() {
  const s = readState(shared, lastState, handled);
  if (!s) return;
  for (const [k, id, at] of s.inputs) noteInput(k, id, at);
  putState(s.buf, s.n, s.at, 'shared');
}

// A geometry frame fetched over HTTP (geometry_fetch.js), decoded on this thread; not one of
// the worker's messages, so not counted in `handled`.
function fetched(buf) {
  performance.mark('mover:geometry', { detail: { bytes: buf.byteLength } });
  const g = decodeGeometry(buf);
  performance.mark('mover:decoded');
  const geometry = store.geometry.slice();
  geometry[g.doc] = g;
  update('geometry', { geometry });
}

function receive(m) {
  switch (m.t) {
    case 'open':
      isOpen = true;
      url = m.url;
      performance.mark('mover:ws-open', { startTime: Math.max(0, local(m.at)) });
      update('connection', { connected: true, status: S.connected });
      return;
    case 'close': closed(); return;
    case 'shared':
      shared = makeShared(0, m.sab);
      return;
    case 'arrivals': if (store.arrivals) for (const [n, at] of m.list) store.arrivals.push({ n, at: local(at), how: 'worker' }); return;
    case 'state':
      noteInput(m.k, m.id, m.tat);
      putState(m.buf, m.n, m.at, 'posted');
      return;
    case 'bad': reportError(new Error(`${m.kind} frame: ${m.message}`)); return; // as a throw would, the next message still handled
    case 'geometry': {
      handled++;
      // When it reached the worker and was decoded there (the benchmark's marks), its size.
      performance.mark('mover:geometry', { startTime: Math.max(0, local(m.at)), detail: { bytes: m.bytes } });
      performance.mark('mover:decoded', { startTime: Math.max(0, local(m.decoded)) });
      const geometry = store.geometry.slice();
      geometry[m.x.doc] = m.x;
      update('geometry', { geometry });
      return;
    }
    case 'history': handled++; update('history-frame', { historyFrame: m.x }); return;
    case 'texture': {
      handled++;
      const t = m.x, textures = store.textures.slice();
      textures[t.doc] = (textures[t.doc] || []).slice();
      textures[t.doc][t.index] = t;
      update('texture', { textures });
      return;
    }
    case 'json': break;
    default: return;
  }
  const j = m.m;
  if (j.type !== 'reply' && j.type !== 'error') handled++;
  switch (j.type) {
    case 'welcome': performance.mark('mover:welcome'); update('welcome', { welcome: j }); settle(j); fetchGeometries(j.docs, boot, fetched); break;
    case 'doc': { if (!store.docs.length) performance.mark('mover:doc'); const docs = store.docs.slice(); docs[j.doc] = j; update('doc', { docs }); stateCame(j.doc, fetched); break; }
    case 'source': { const sources = store.sources.slice(); sources[j.doc] = j; update('source', { sources }); break; }
    case 'drive': update('drive', { drive: j }); break;
    case 'reply': case 'error': settle(j); break;
    default: break;
  }
}
