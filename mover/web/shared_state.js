// shared_state.js - the newest state frame in a SharedArrayBuffer, written by the socket's
// worker (socket_worker.js) and read by the page at each animation frame (connection.js), so
// that a state that reached the worker while Chrome held the page's tasks after a key event is
// seen in the page's next main frame (docs/mover.md, "Input latency").  Only when the page is
// cross-origin isolated (the server's COOP and COEP headers); otherwise the states come by
// postMessage only.
//
// The layout (bytes), under a sequence lock (as Linux's seqlock: the reader retries at its next
// frame when the writer was in the middle of it):
//   0  int32 seq, odd while the worker writes, even when the buffer is whole
//   4  int32 the frame's length      8  int32 n, the worker's count of state frames
//   12 int32 barrier: how many messages other than states and replies the worker had posted
//      before this frame (the page takes the frame only once it has handled as many, so that
//      a state never overtakes the document, drive or geometry it belongs to)
//   16 int32 k, the input changes so far  24 float64 the frame's arrival at the worker
//   32 RING times [float64 input id, float64 arrival]: the newest input changes, at k % RING
//   DATA the frame's bytes.
// An arrival is performance.timeOrigin + performance.now() in the worker: the clock both
// threads share.
export const RING = 32, DATA = 1024;

export function makeShared(cap, sab) {
  if (!sab) {
    if (!self.crossOriginIsolated || typeof SharedArrayBuffer !== 'function') return null;
    sab = new SharedArrayBuffer(DATA + cap);
  }
  return { sab, i32: new Int32Array(sab, 0, 8), f64: new Float64Array(sab, 0, DATA / 8), bytes: new Uint8Array(sab),
    cap: sab.byteLength - DATA, seen: -1 };
}

// The worker: an input change (the frame's input id differs from the last one's).
export function writeInput(s, k, id, at) {
  const r = 4 + 2 * (k % RING);
  s.f64[r] = id;
  s.f64[r + 1] = at;
}

// The worker: the frame, whole, or false when it does not fit.
export function writeState(s, buf, n, barrier, k, at) {
  if (buf.byteLength > s.cap) return false;
  const { i32, f64, bytes } = s;
  Atomics.store(i32, 0, i32[0] + 1);
  i32[1] = buf.byteLength; i32[2] = n; i32[3] = barrier; i32[4] = k;
  f64[3] = at;
  bytes.set(new Uint8Array(buf), DATA);
  Atomics.store(i32, 0, i32[0] + 1);
  return true;
}

// The page: the newest frame if it is newer than `after` (a state number) and its barrier has
// been passed, as {buf (a copy), n, barrier, k, at, inputs: [[k, id, at]...]}; else null.
export function readState(s, after, handled) {
  const { i32, f64, bytes } = s;
  const seq = Atomics.load(i32, 0);
  if (seq & 1 || seq === s.seen) return null;
  const len = i32[1], n = i32[2], barrier = i32[3], k = i32[4], at = f64[3];
  if (n <= after || barrier > handled || len < 0 || len > s.cap) return null;
  const buf = new ArrayBuffer(len);
  new Uint8Array(buf).set(bytes.subarray(DATA, DATA + len));
  const inputs = [];
  for (let j = Math.max(1, k - RING + 1); j <= k; j++) { const r = 4 + 2 * (j % RING); inputs.push([j, f64[r], f64[r + 1]]); }
  if (Atomics.load(i32, 0) !== seq) return null; // written meanwhile: the next frame's turn
  s.seen = seq;
  return { buf, n, barrier, k, at, inputs };
}
