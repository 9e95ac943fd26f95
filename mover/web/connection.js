// connection.js - the WebSocket to the server: requests with ids answered by promises, and
// every message the server sends put into the store.
import { store, update } from './store.js';
import { frameKind, decodeGeometry, decodeTexture, decodeState, decodeHistory } from './frames.js';
import { S } from './strings.js';
import { fetchGeometries, stateCame } from './geometry_fetch.js';

let socket = null;
let boot = null;
let nextId = 1;
const pending = new Map();

export function connect() {
  // boot.js has opened the socket, on which the server greeted the page (its hello, id 0),
  // while the bundle loaded; its queued messages are handled after this module's caller has
  // run, when every view listens.
  boot = window.moverBoot;
  if (!boot || boot.closed) return Promise.reject(new Error(S.disconnected));
  socket = boot.socket;
  const welcome = new Promise((resolve, reject) => pending.set(0, { resolve, reject }));
  const opened = () => update('connection', { connected: true, status: S.connected });
  socket.addEventListener('open', opened);
  socket.onclose = () => {
    update('connection', { connected: false, status: S.disconnected, statusError: true });
    for (const [, p] of pending) p.reject(new Error(S.disconnected));
    pending.clear();
  };
  queueMicrotask(() => {
    if (boot.opened) opened(); // already open: boot.js saw it
    for (const data of boot.queued) receive(data);
    boot.queued = [];
    socket.onmessage = (ev) => receive(ev.data);
  });
  return welcome;
}

// Sends a request; resolves with its reply (or its welcome), rejects with its error.
export function request(msg) {
  const id = nextId++;
  const p = new Promise((resolve, reject) => {
    pending.set(id, { resolve, reject });
    socket.send(JSON.stringify({ v: 2, id, ...msg }));
  });
  p.id = id;
  return p;
}

function settle(m) {
  const p = pending.get(m.id);
  if (!p) return;
  pending.delete(m.id);
  if (m.type === 'error') { const e = new Error(m.message); e.code = m.code; p.reject(e); } else p.resolve(m);
}

function receive(data) {
  if (data instanceof ArrayBuffer) {
    const kind = frameKind(data);
    if (kind === 'geometry') {
      performance.mark('mover:geometry');
      const g = decodeGeometry(data);
      performance.mark('mover:decoded');
      const geometry = store.geometry.slice();
      geometry[g.doc] = g;
      update('geometry', { geometry });
    } else if (kind === 'state') {
      const f = decodeState(data);
      f.received = performance.now();
      update('state', { state: f });
    } else if (kind === 'history') {
      update('history-frame', { historyFrame: decodeHistory(data) });
    } else if (kind === 'texture') {
      const t = decodeTexture(data);
      const textures = store.textures.slice();
      textures[t.doc] = (textures[t.doc] || []).slice();
      textures[t.doc][t.index] = t;
      update('texture', { textures });
    }
    return;
  }
  const m = JSON.parse(data);
  switch (m.type) {
    case 'welcome': performance.mark('mover:welcome'); update('welcome', { welcome: m }); settle(m); fetchGeometries(m.docs, boot, receive); break;
    case 'doc': { if (!store.docs.length) performance.mark('mover:doc'); const docs = store.docs.slice(); docs[m.doc] = m; update('doc', { docs }); stateCame(m.doc, receive); break; }
    case 'source': { const sources = store.sources.slice(); sources[m.doc] = m; update('source', { sources }); break; }
    case 'drive': update('drive', { drive: m }); break;
    case 'reply': case 'error': settle(m); break;
    default: break;
  }
}
