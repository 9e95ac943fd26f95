// frames.js - the server's binary frames (docs/mover-protocol.md): geometry and textures,
// read as typed-array views of the message without copying.
const GEOMETRY = 0x474d464f, TEXTURE = 0x5854464f;
const pad4 = (n) => (n + 3) & ~3;

export function frameKind(buf) {
  if (buf.byteLength < 8) return null;
  const magic = new DataView(buf).getUint32(0, true);
  return magic === GEOMETRY ? 'geometry' : magic === TEXTURE ? 'texture' : null;
}

export function decodeGeometry(buf) {
  const h = new Uint32Array(buf, 0, 16);
  if (h[0] !== GEOMETRY || h[1] !== 1) throw new Error('not a version 1 geometry frame');
  const [ntri, npoly, nruns, nseg, nsets, nrefs] = [h[4], h[5], h[6], h[7], h[8], h[9]];
  let off = 64;
  const take = (Type, n, bytes) => { const a = new Type(buf, off, n); off += bytes; return a; };
  const g = { doc: h[2], hash: h[3], ntri, npoly };
  g.positions = take(Float32Array, ntri * 9, ntri * 36);
  g.normals = take(Int16Array, ntri * 9, pad4(ntri * 18));
  g.polyFirst = take(Uint32Array, npoly + 1, (npoly + 1) * 4);
  g.thresholds = take(Float32Array, npoly * 2, npoly * 8);
  const runs = take(Uint32Array, nruns * 6, nruns * 24);
  g.setOffsets = take(Uint32Array, nsets + 1, (nsets + 1) * 4);
  g.setLights = take(Uint32Array, nrefs, nrefs * 4);
  g.segments = take(Float32Array, nseg * 6, nseg * 24);
  g.segMaterial = take(Uint32Array, nseg, nseg * 4);
  if (off !== buf.byteLength) throw new Error(`geometry frame: ${buf.byteLength} bytes, expected ${off}`);
  g.runs = [];
  for (let i = 0; i < nruns; i++) {
    const r = runs.subarray(6 * i, 6 * i + 6);
    const set = r[5];
    g.runs.push({ first: r[0], count: r[1], material: r[2], texture: r[3], lmodel: r[4],
      lights: Array.from(g.setLights.subarray(g.setOffsets[set], g.setOffsets[set + 1])) });
  }
  return g;
}

export function decodeTexture(buf) {
  const h = new Uint32Array(buf, 0, 8);
  if (h[0] !== TEXTURE || h[1] !== 1) throw new Error('not a version 1 texture frame');
  return { doc: h[2], index: h[3], format: ['', 'png', 'jpeg', 'rgba'][h[4]] || '', width: h[5], height: h[6],
    bytes: new Uint8Array(buf, 32, h[7]) };
}

// The polygon a triangle belongs to (binary search of the polygons' first triangles).
export function polygonOfTriangle(g, tri) {
  let lo = 0, hi = g.npoly - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (g.polyFirst[mid] <= tri) lo = mid; else hi = mid - 1;
  }
  return lo;
}
