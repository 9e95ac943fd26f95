// geometry_fetch.js - the documents' geometry frames at the start, fetched over HTTP (GET
// /geometry/N) rather than sent on the WebSocket: the page's greeting asks for that (boot.js,
// "&geometry=http"), and boot.js fetches the first document's frame at once, which the server
// answers as soon as the compile has built it.  A large frame comes through a fetch in a few
// large reads, where on the socket it comes in many small ones, each a task of the page's
// thread (docs/mover.md, "How fast it opens").  A fetched frame is handled only if it is the
// geometry the document's state names (its geometry revision): a newer one comes on the socket.
import { store } from './store.js';
import { geometryKey } from './frames.js';

const early = new Map(); // doc -> a frame that came before the document's state

const get = (i) => fetch(`/geometry/${i}`).then((r) => (r.ok ? r.arrayBuffer() : null)).catch(() => null);

function offer(i, buf, handle) {
  const d = store.docs[i];
  if (!d) { early.set(i, buf); return; }
  const key = geometryKey(buf);
  if (d.geometry && d.geometry.revision === key && store.geometry[i]?.revision !== key) handle(buf);
}

// After the welcome: each of the `count` documents' frames (the first one boot.js's).
export function fetchGeometries(count, boot, handle) {
  for (let i = 0; i < count; i++) {
    const p = i === 0 && boot.geometry ? boot.geometry : get(i);
    p.then((buf) => { if (buf) offer(i, buf, handle); });
  }
}

// A document's state came: the frame that came before it, if any, is handled now.
export function stateCame(i, handle) {
  const buf = early.get(i);
  if (buf) { early.delete(i); offer(i, buf, handle); }
}
