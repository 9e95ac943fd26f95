// socket_worker.js - the page's WebSocket, in a dedicated worker (boot.js starts it; the build
// bundles it alone as /socket.js): the state frames arrive, are timed and are decoded off the
// page's main thread, whatever that thread is doing.  docs/mover.md, "Input latency", says why:
// after every key event Chrome holds the page's network tasks and posted messages until its
// next main frame, and on a software renderer that frame waits for the drawing of the last one;
// a worker's own tasks are not held.
//
// To the page (postMessage; every ArrayBuffer transferred, never copied):
//   {t: 'open', url, at}                  the socket is open
//   {t: 'close', code, reason, at}        it closed (or never opened)
//   {t: 'json', m}                        a JSON message, parsed
//   {t: 'geometry' | 'texture' | 'history', x, at, decoded, bytes}   a binary frame, decoded
//                                         (frames.js), when, and its size
//   {t: 'bad', kind, message, at}         a binary frame that did not decode
//   {t: 'state', buf, n, at, k, id, tat}  a state frame as sent (the page decodes it), its number
//                                         n, its arrival; k, id, tat: the newest input change
//   {t: 'shared', sab}                    the shared buffer holding the newest state (below)
//   {t: 'arrivals', list: [[n, at]...]}   each state's arrival, twice a second
// From the page: {t: 'send', data} (a JSON request, sent in order; queued until the socket is
// open, dropped once it has closed) and {t: 'close'}.
//
// `at` is when the message reached this worker, on the clock both threads share:
// performance.timeOrigin + performance.now(), in ms.
//
// When the page is cross-origin isolated (the server's COOP and COEP headers), each state frame
// is also written into a SharedArrayBuffer (shared_state.js), which the page reads at each
// animation frame: so a state that arrived while Chrome held the page's tasks is seen in the
// page's next main frame, not after it.
import { frameKind, decodeGeometry, decodeTexture, decodeHistory } from './frames.js';
import { RING, makeShared, writeInput, writeState } from './shared_state.js';

const now = () => performance.timeOrigin + performance.now();

let socket = null, open = false, closed = false;
const waiting = [];          // requests asked before the socket opened
let barrier = 0, n = 0;      // messages posted that a state must not overtake; states received
let lastInput = -1, k = 0, lastAt = 0;  // input changes: the newest id, how many, its arrival
let shared = null;           // shared_state.js
let arrivals = [];           // [n, at] of each state, posted to the page twice a second

// The ArrayBuffers under a decoded frame's typed arrays, to transfer them.
function buffers(x, out = new Set()) {
  if (ArrayBuffer.isView(x)) out.add(x.buffer);
  else if (x instanceof ArrayBuffer) out.add(x);
  else if (x && typeof x === 'object') for (const v of Object.values(x)) buffers(v, out);
  return [...out];
}

// The newest state into the shared buffer, a larger one first when it does not fit.
function share(buf, at) {
  if (!shared) return;
  if (!writeState(shared, buf, n, barrier, k, at)) {
    const bigger = makeShared(Math.max(2 * shared.cap, buf.byteLength));
    bigger.f64.set(shared.f64.subarray(4, 4 + 2 * RING), 4); // the input changes
    shared = bigger;
    postMessage({ t: 'shared', sab: shared.sab });
    writeState(shared, buf, n, barrier, k, at);
  }
}

function state(buf, at) {
  n++;
  if (buf.byteLength >= 64) {
    const dv = new DataView(buf), id = dv.getUint32(56, true) + dv.getUint32(60, true) * 2 ** 32;
    if (id !== lastInput) {
      lastInput = id; lastAt = at; k++;
      if (shared) writeInput(shared, k, id, at);
    }
  }
  share(buf, at);
  arrivals.push([n, at]);
  if (arrivals.length > 4096) arrivals = arrivals.slice(-2048);
  postMessage({ t: 'state', buf, n, at, k, id: lastInput, tat: lastAt }, [buf]);
}

function receive(data) {
  const at = now();
  if (typeof data === 'string') {
    let m;
    try { m = JSON.parse(data); } catch { return; }
    if (m.type !== 'reply' && m.type !== 'error') barrier++;
    postMessage({ t: 'json', m, at });
    return;
  }
  const kind = frameKind(data);
  if (kind === 'state') { state(data, at); return; }
  const decode = kind === 'geometry' ? decodeGeometry : kind === 'texture' ? decodeTexture : kind === 'history' ? decodeHistory : null;
  if (!decode) return;
  let x;
  try {
    x = decode(data);
  } catch (e) {
    postMessage({ t: 'bad', kind, message: String(e?.message || e), at });
    return;
  }
  barrier++;
  postMessage({ t: kind, x, at, decoded: now(), bytes: data.byteLength }, buffers(x));
}

function start() {
  shared = makeShared(64 * 1024);
  if (shared) postMessage({ t: 'shared', sab: shared.sab });
  // "?hello=1": the server greets the page as if its first message were the hello (id 0),
  // as soon as the socket is open (docs/mover-protocol.md).
  const url = `ws://${self.location.host}/?hello=1&geometry=http`;
  try {
    socket = new WebSocket(url, 'offc-mover-1');
  } catch (e) {
    closed = true;
    postMessage({ t: 'close', code: 0, reason: String(e?.message || e), at: now() });
    return;
  }
  socket.binaryType = 'arraybuffer';
  socket.onopen = () => {
    open = true;
    postMessage({ t: 'open', url, at: now() });
    for (const d of waiting) socket.send(d);
    waiting.length = 0;
  };
  socket.onmessage = (ev) => receive(ev.data);
  socket.onclose = (ev) => {
    open = false; closed = true;
    waiting.length = 0;
    postMessage({ t: 'close', code: ev.code, reason: ev.reason, at: now() });
  };
}

self.onmessage = (ev) => {
  const m = ev.data;
  if (m.t === 'send') {
    if (open) socket.send(m.data);
    else if (!closed) waiting.push(m.data);
  } else if (m.t === 'close' && socket) {
    socket.close();
  }
};

start();
// Each state's arrival, for the benchmark's diagnostics (store.arrivals).
setInterval(() => {
  if (!arrivals.length) return;
  postMessage({ t: 'arrivals', list: arrivals });
  arrivals = [];
}, 500);
