// frames.js - the server's binary frames (docs/mover-protocol.md): geometry and textures,
// read as typed-array views of the message without copying.
const GEOMETRY = 0x474d464f, TEXTURE = 0x5854464f, STATE = 0x5453464f, HISTORY = 0x5348464f;
const pad4 = (n) => (n + 3) & ~3;

export function frameKind(buf) {
  if (buf.byteLength < 8) return null;
  const magic = new DataView(buf).getUint32(0, true);
  return magic === GEOMETRY ? 'geometry' : magic === TEXTURE ? 'texture' : magic === STATE ? 'state'
    : magic === HISTORY ? 'history' : null;
}

// The key of the geometry a version 2 geometry frame holds (its header's fourth word, the
// document's geometry revision, which its state names as geometry.revision: it changes with
// any of the frame's bytes), without decoding it; -1 for what is not such a frame.
export function geometryKey(buf) {
  if (buf.byteLength < 64) return -1;
  const h = new Uint32Array(buf, 0, 4);
  return h[0] === GEOMETRY && h[1] === 2 ? h[3] : -1;
}

// The geometry frame, version 2 (docs/mover-protocol.md): the vertices once each and an index
// buffer of the triangles, each polygon's normal once.  The views draw non-indexed triangles
// with each polygon's normal on its corners (flat shading: docs/mover.md says why), so the
// frame is expanded here into what version 1 sent: positions and normals per corner, each
// polygon's first triangle and thresholds.  g.vertices and g.index stay, as sent.
export function decodeGeometry(buf) {
  const h = new Uint32Array(buf, 0, 16);
  if (h[0] !== GEOMETRY || h[1] !== 2) throw new Error('not a version 2 geometry frame');
  const [ntri, npoly, nruns, nseg, nsets, nrefs, nvert, iw, nsizes, nthr] = h.subarray(4, 14);
  if (iw !== 2 && iw !== 4) throw new Error(`geometry frame: index width ${iw}`);
  const expected = 64 + nvert * 12 + pad4(ntri * 3 * iw) + pad4(npoly * 6) + nsizes * 8 + nthr * 12 + nruns * 24 +
    (nsets + 1) * 4 + nrefs * 4 + nseg * 28;
  if (expected !== buf.byteLength) throw new Error(`geometry frame: ${buf.byteLength} bytes, expected ${expected}`);
  let off = 64;
  const take = (Type, n, bytes) => { const a = new Type(buf, off, n); off += bytes; return a; };
  const g = { doc: h[2], revision: h[3], ntri, npoly, nvert };
  g.vertices = take(Float32Array, nvert * 3, nvert * 12);
  g.index = take(iw === 2 ? Uint16Array : Uint32Array, ntri * 3, pad4(ntri * 3 * iw));
  const pn = take(Int16Array, npoly * 3, pad4(npoly * 6));
  const sizes = take(Uint32Array, nsizes * 2, nsizes * 8);
  const thr = new DataView(buf, off, nthr * 12); off += nthr * 12;
  const runs = take(Uint32Array, nruns * 6, nruns * 24);
  g.setOffsets = take(Uint32Array, nsets + 1, (nsets + 1) * 4);
  g.setLights = take(Uint32Array, nrefs, nrefs * 4);
  g.segments = take(Float32Array, nseg * 6, nseg * 24);
  g.segMaterial = take(Uint32Array, nseg, nseg * 4);
  // Each polygon's first triangle, from the runs of one triangle count.
  g.polyFirst = new Uint32Array(npoly + 1);
  let p = 0, t = 0;
  for (let r = 0; r < nsizes; r++) {
    const n = sizes[2 * r], k = sizes[2 * r + 1];
    if (p + n > npoly) throw new Error('geometry frame: more polygons in the size runs than in the header');
    for (let e = p + n; p < e; p++) { g.polyFirst[p] = t; t += k; }
  }
  if (p !== npoly || t !== ntri) throw new Error('geometry frame: the size runs do not add up to the header');
  g.polyFirst[npoly] = t;
  g.thresholds = new Float32Array(npoly * 2);
  for (let r = 0; r < nthr; r++) {
    const first = thr.getUint32(12 * r, true), end = r + 1 < nthr ? thr.getUint32(12 * (r + 1), true) : npoly;
    if (first > end || end > npoly) throw new Error('geometry frame: threshold runs out of order');
    const br = thr.getFloat32(12 * r + 4, true), be = thr.getFloat32(12 * r + 8, true);
    for (let i = first; i < end; i++) { g.thresholds[2 * i] = br; g.thresholds[2 * i + 1] = be; }
  }
  // Per corner: the vertex's position and its polygon's normal.
  const pos = new Float32Array(ntri * 9), nrm = new Int16Array(ntri * 9), v = g.vertices, idx = g.index;
  for (let i = 0; i < npoly; i++) {
    const nx = pn[3 * i], ny = pn[3 * i + 1], nz = pn[3 * i + 2];
    for (let c = 3 * g.polyFirst[i], e = 3 * g.polyFirst[i + 1]; c < e; c++) {
      const j = 3 * idx[c];
      if (j >= v.length) throw new Error('geometry frame: an index past the vertices');
      pos[3 * c] = v[j]; pos[3 * c + 1] = v[j + 1]; pos[3 * c + 2] = v[j + 2];
      nrm[3 * c] = nx; nrm[3 * c + 1] = ny; nrm[3 * c + 2] = nz;
    }
  }
  g.positions = pos;
  g.normals = nrm;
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

// The drive's state frame (docs/mover-protocol.md, "The state frame"): every object's pose,
// the detailed objects' state, forces, controls and grab, the shards, the broken and bent
// polygons.  drive: the last "drive" message (for the objects' force and control counts).
export function decodeState(buf) {
  const dv = new DataView(buf);
  const u = (i) => dv.getUint32(4 * i, true);
  if (u(0) !== STATE || u(1) !== 2) throw new Error('not a version 2 state frame');
  const f = {
    revision: u(2), flags: u(3), playing: !!(u(3) & 1), replaying: !!(u(3) & 2), behind: !!(u(3) & 4),
    recordingFull: !!(u(3) & 8), pending: !!(u(3) & 16),
    step: u(4) + u(5) * 2 ** 32, end: u(6) + u(7) * 2 ** 32, nobjects: u(8), precision: u(9), seq: u(13),
    inputId: u(14) + u(15) * 2 ** 32,
  };
  let off = 64;
  f.time = dv.getFloat64(off, true); f.speed = dv.getFloat64(off + 8, true); off += 16;
  const per = f.precision === 32 ? 4 : 8;
  f.poses = f.precision === 32 ? new Float32Array(buf, off, 7 * f.nobjects) : new Float64Array(buf, off, 7 * f.nobjects);
  off += 7 * f.nobjects * per;
  off = (off + 7) & ~7;
  f.detail = [];
  for (let k = 0; k < u(10); k++) {
    const d = { index: dv.getUint32(off, true), nforces: dv.getUint32(off + 4, true), ncontrols: dv.getUint32(off + 8, true) };
    const fl = dv.getUint32(off + 12, true);
    d.frozen = !!(fl & 1); d.asleep = !!(fl & 2); d.grabbed = !!(fl & 4);
    off += 16;
    const x = new Float64Array(buf, off, 20);
    d.euler = [x[0], x[1], x[2]]; d.velocity = [x[3], x[4], x[5]]; d.angular = [x[6], x[7], x[8]];
    d.specific = [x[9], x[10], x[11]]; d.mass = x[12];
    d.grab = x[13] ? { point: [x[14], x[15], x[16]], target: [x[17], x[18], x[19]] } : null;
    off += 160;
    d.forces = [];
    for (let i = 0; i < d.nforces; i++, off += 64) {
      const y = new Float64Array(buf, off, 8);
      d.forces.push({ origin: [y[0], y[1], y[2]], vector: [y[3], y[4], y[5]], magnitude: y[6], asleep: !!(y[7] & 1), atLimit: !!(y[7] & 2) });
    }
    d.controls = [];
    for (let i = 0; i < d.ncontrols; i++, off += 56) {
      const y = new Float64Array(buf, off, 7);
      d.controls.push({ translation: [y[0], y[1], y[2]], rotation: [y[3], y[4], y[5]], clamped: !!y[6] });
    }
    f.detail.push(d);
  }
  f.shards = new Float32Array(buf, off, 9 * u(11));
  off += 36 * u(11);
  f.deform = [];
  for (let k = 0; k < u(12); k++, off += 24)
    f.deform.push({ object: dv.getUint32(off, true), polygon: dv.getUint32(off + 4, true), state: dv.getUint32(off + 8, true),
      point: [dv.getFloat32(off + 12, true), dv.getFloat32(off + 16, true), dv.getFloat32(off + 20, true)] });
  // The DIS ghosts (offc mover --dis): entity, force, type, marking, box, pose.
  const nghosts = dv.getUint32(off, true);
  off += 8;
  f.ghosts = [];
  for (let k = 0; k < nghosts; k++, off += 104) {
    const b = new Uint8Array(buf, off + 16, 20);
    let marking = '';
    for (let i = 8; i < 19 && b[i]; i++) marking += String.fromCharCode(b[i] >= 32 && b[i] < 127 ? b[i] : 63);
    f.ghosts.push({ id: [dv.getUint32(off, true), dv.getUint32(off + 4, true), dv.getUint32(off + 8, true)],
      force: dv.getUint32(off + 12, true),
      type: [b[0], b[1], b[2] | (b[3] << 8), b[4], b[5], b[6], b[7]], marking,
      extent: [dv.getFloat32(off + 36, true), dv.getFloat32(off + 40, true), dv.getFloat32(off + 44, true)],
      position: [dv.getFloat64(off + 48, true), dv.getFloat64(off + 56, true), dv.getFloat64(off + 64, true)],
      quaternion: [dv.getFloat64(off + 72, true), dv.getFloat64(off + 80, true), dv.getFloat64(off + 88, true),
        dv.getFloat64(off + 96, true)] });
  }
  if (off !== buf.byteLength) throw new Error(`state frame: ${buf.byteLength} bytes, expected ${off}`);
  return f;
}

// The drive's history frame: recorded steps of some objects, each step a block of float64s.
export function decodeHistory(buf) {
  const dv = new DataView(buf);
  const u = (i) => dv.getUint32(4 * i, true);
  if (u(0) !== HISTORY || u(1) !== 1) throw new Error('not a version 1 history frame');
  const h = { revision: u(2), from: u(3) + u(4) * 2 ** 32, count: u(5), every: u(6) + u(9) * 2 ** 32, nobjects: u(7), stride: u(8) };
  h.objects = Array.from(new Uint32Array(buf, 64, h.nobjects));
  const off = (64 + 4 * h.nobjects + 7) & ~7;
  h.values = new Float64Array(buf, off, h.count * h.stride);
  return h;
}
