// mover_bench.mjs - `make bench` for the Mover Tool: the time from starting `offc mover` to
// the first rendered frame in headless chromium (already running: its own start is not the
// tool's), for the jet and the generated million-polygon object, with the geometry frame's
// bytes per polygon as the page received them; then the server's figures (bytes per polygon,
// recompile latency) from moverbench.  With OFFC_BEFORE=path (an earlier offc binary: the
// page is embedded in it) the same runs are made with it too, taking turns in the order
// A B B A A B ... (the one that went first in a turn came out slower in every ninth-session
// run: the previous open's teardown is still on the machine), each open after the last one's
// page and browser have settled, so that the two are compared under the same load.  Figures
// on a shared machine are noisy: they are printed as measured, medians with how many runs
// each is of, with the load average and the aims beside them.
import { execFileSync } from 'node:child_process';
import { existsSync, writeFileSync } from 'node:fs';
import { loadavg } from 'node:os';
import path from 'node:path';
import { startMover, stopMover, launch, openPage } from '../tests/browser/lib.mjs';

const OFFC = process.env.OFFC || 'build/offc';
const BEFORE = process.env.OFFC_BEFORE || '';
const OUT = process.env.OUT || 'build/bench';
const GENOBJ = process.env.GENOBJ || path.join(OUT, 'genobj');
const MOVERBENCH = process.env.MOVERBENCH || path.join(OUT, 'moverbench');

function generate(n, file) {
  if (!existsSync(file)) writeFileSync(file, execFileSync(GENOBJ, [String(n)], { maxBuffer: 1 << 30 }));
  return file;
}

const median = (xs, key) => xs.slice().sort((a, b) => key(a) - key(b))[Math.floor(xs.length / 2)];

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A closed page's renderer tears its compositor down about a second after it is closed (a
// delayed task), and offc's exit and the browser's clean-up of the page follow: the next open
// waits this long, so that it does not share the machine with the last one's leavings.
const SETTLE_MS = 1500;

// offcs: the binaries to time, taking turns run by run, the first of a turn alternating
// (A B, B A, A B, ...); warmups: opens of each made first and not counted (the file's pages
// and the binary's not yet in the page cache).  The median of each, with its run count.
async function firstFrame(browser, file, runs, offcs = [OFFC], warmups = 0) {
  const times = offcs.map(() => []);
  for (let i = -warmups; i < runs; i++) {
    const order = offcs.map((_, b) => b);
    if (i % 2 !== 0) order.reverse();
    for (const b of order) {
      const errors = [];
      // The tab is open before offc starts: the browser's own start is not the tool's.
      const page = await browser.context.newPage();
      page.on('pageerror', (e) => errors.push(e.message));
      // The geometry frame as the page received it: the largest binary message before the
      // first frame, or the fetched frame (GET /geometry/N, its length as the server sent it).
      let frameBytes = 0;
      page.on('websocket', (ws) => ws.on('framereceived', (f) => {
        if (typeof f.payload !== 'string') frameBytes = Math.max(frameBytes, f.payload.length);
      }));
      page.on('response', (r) => {
        if (new URL(r.url()).pathname.startsWith('/geometry/')) frameBytes = Math.max(frameBytes, Number(r.headers()['content-length'] || 0));
      });
      // When the first frame's pixels are there: the page marks the frame when three.js has
      // issued its draws; the browser's GPU process draws them afterwards (and compiles what
      // it has not yet), so a pixel read back right then waits for the frame itself.
      await page.addInitScript(() => {
        const mark = performance.mark.bind(performance);
        performance.mark = (name, ...rest) => {
          const r = mark(name, ...rest);
          if (name === 'mover:first-frame') {
            const gl = document.querySelector('#view canvas')?.getContext('webgl2');
            if (gl) gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
            mark('mover:pixels');
          }
          return r;
        };
      });
      await sleep(300); // the new tab's own start is over
      const m = await startMover(offcs[b], [file]);
      const printed = Date.now() - m.startedAt;
      await page.goto(m.url);
      await page.waitForFunction(() => window.mover && window.mover.firstFrame > 0, null, { timeout: 600000 });
      const t = await page.evaluate(() => ({ first: window.mover.firstFrame, origin: performance.timeOrigin,
        npoly: window.mover.store.geometry[0]?.npoly || 0,
        programs: window.mover.programs ? `${window.mover.programs().warm} by the warm-up, ${window.mover.firstFramePrograms} in all at the first frame` : '-',
        marks: Object.fromEntries(performance.getEntriesByType('mark').map((k) => [k.name, k.startTime])) }));
      const pixels = t.marks['mover:pixels'];
      if (i >= 0) times[b].push({ total: pixels === undefined ? t.first - m.startedAt : t.origin + pixels - m.startedAt,
        drawn: t.first - m.startedAt, printed, url: t.origin - m.startedAt, marks: t.marks, programs: t.programs,
        perPolygon: t.npoly ? frameBytes / t.npoly : 0 });
      await page.close();
      await stopMover(m);
      await sleep(SETTLE_MS);
      if (errors.length) throw new Error(errors.join('\n'));
    }
  }
  return times.map((x) => ({ ...median(x, (y) => y.total), runs: x.length }));
}

// The floor: headless chromium's own time to a first frame of a page as small as WebGL gets,
// from asking for the page: a canvas the size of the tool's view, a WebGL2 context, one short
// program compiled, linked and checked, one triangle drawn and a pixel of it read back (what
// the tool's first frame cannot do without; read back as the tool's is).  Measured in the same
// browser, between the tool's runs, so under the same load.
const FLOOR_PAGE = 'data:text/html,' + encodeURIComponent(`<!doctype html><body style="margin:0">
<canvas id="c" width="940" height="549"></canvas><script>
const gl = document.getElementById('c').getContext('webgl2', { antialias: false, preserveDrawingBuffer: true });
const sh = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; };
const p = gl.createProgram();
gl.attachShader(p, sh(gl.VERTEX_SHADER, '#version 300 es\\nin vec2 a; void main() { gl_Position = vec4(a, 0.0, 1.0); }'));
gl.attachShader(p, sh(gl.FRAGMENT_SHADER, '#version 300 es\\nprecision highp float; out vec4 o; void main() { o = vec4(0.6, 0.3, 0.1, 1.0); }'));
gl.linkProgram(p);
if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
gl.useProgram(p);
gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-0.5, -0.5, 0.5, -0.5, 0, 0.5]), gl.STATIC_DRAW);
gl.enableVertexAttribArray(0);
gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
gl.clearColor(0.1, 0.12, 0.15, 1); gl.clear(gl.COLOR_BUFFER_BIT); gl.drawArrays(gl.TRIANGLES, 0, 3);
gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
window.firstFrame = performance.timeOrigin + performance.now();
</script>`);

// The same floor with a million triangles: what SwiftShader's rasterising of the tool's
// million-polygon object costs at the least, so that the tool's "drawn to its pixels" can be
// read against it.  The triangles are a sphere of 500 x 1000 quads (999,000 triangles after
// the poles' degenerate ones are left out, about as many as build/bench/large.off's), drawn
// as the tool draws its object: not indexed, a float32 position and an int16 normal per
// corner, one directional light in a short shader, depth tested, filling about the part of
// the view the tool's front view gives the sphere.  The page times its own parts: making the
// triangles in script (not the tool's cost: its decoder does that from the frame), the
// upload (bufferData), and the draw with its read-back (the floor of the tool's "drawn to its
// pixels"; the program's first draw routine is compiled then too, as the tool's is).
const FLOOR_1M_PAGE = 'data:text/html,' + encodeURIComponent(`<!doctype html><body style="margin:0">
<canvas id="c" width="940" height="549"></canvas><script>
const t0 = performance.now();
const gl = document.getElementById('c').getContext('webgl2', { antialias: false, preserveDrawingBuffer: true });
const sh = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; };
const p = gl.createProgram();
gl.attachShader(p, sh(gl.VERTEX_SHADER, '#version 300 es\\nin vec3 a; in vec3 n; out vec3 vn; void main() { vn = n; gl_Position = vec4(a.x * 0.58, a.y, -a.z * 0.5, 1.0); }'));
gl.attachShader(p, sh(gl.FRAGMENT_SHADER, '#version 300 es\\nprecision highp float; in vec3 vn; out vec4 o; void main() { float d = max(dot(normalize(vn), normalize(vec3(0.3, 0.5, 0.8))), 0.0); o = vec4(vec3(0.2) + vec3(0.6, 0.3, 0.1) * d, 1.0); }'));
gl.bindAttribLocation(p, 0, 'a');
gl.bindAttribLocation(p, 1, 'n');
gl.linkProgram(p);
if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
const t1 = performance.now();
const NU = 1000, NV = 500, R = 0.8;
const pos = new Float32Array(NU * NV * 18), nrm = new Int16Array(NU * NV * 18);
let k = 0;
const corner = (u, v) => { const th = (2 * Math.PI * u) / NU, ph = (Math.PI * v) / NV;
  const x = Math.sin(ph) * Math.cos(th), y = Math.cos(ph), z = Math.sin(ph) * Math.sin(th);
  pos[k] = R * x; pos[k + 1] = R * y; pos[k + 2] = R * z; nrm[k] = x * 32767; nrm[k + 1] = y * 32767; nrm[k + 2] = z * 32767; k += 3; };
for (let v = 0; v < NV; v++) for (let u = 0; u < NU; u++) {
  if (v > 0) { corner(u, v); corner(u + 1, v); corner(u + 1, v + 1); }
  if (v < NV - 1) { corner(u, v); corner(u + 1, v + 1); corner(u, v + 1); }
}
const ncorners = k / 3;
const t2 = performance.now();
gl.useProgram(p);
gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
gl.bufferData(gl.ARRAY_BUFFER, pos.subarray(0, k), gl.STATIC_DRAW);
gl.enableVertexAttribArray(0);
gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
gl.bufferData(gl.ARRAY_BUFFER, nrm.subarray(0, k), gl.STATIC_DRAW);
gl.enableVertexAttribArray(1);
gl.vertexAttribPointer(1, 3, gl.SHORT, true, 0, 0);
gl.enable(gl.DEPTH_TEST);
const t3 = performance.now();
gl.clearColor(0.1, 0.12, 0.15, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT); gl.drawArrays(gl.TRIANGLES, 0, ncorners);
const px = new Uint8Array(4);
gl.readPixels(470, 274, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
const t4 = performance.now();
window.floor1m = { triangles: ncorners / 3, link: t1 - t0, make: t2 - t1, upload: t3 - t2, draw: t4 - t3, pixel: Array.from(px) };
window.firstFrame = performance.timeOrigin + t4;
</script>`);

// The million-triangle floor: its first frame from asking for the page, less the script's
// making of the triangles; and its parts (the median run's).
async function floor1m(browser, runs) {
  const times = [];
  for (let i = 0; i < runs; i++) {
    const page = await browser.context.newPage();
    const t0 = Date.now();
    await page.goto(FLOOR_1M_PAGE);
    await page.waitForFunction(() => window.firstFrame > 0, null, { timeout: 600000 });
    const r = await page.evaluate(() => ({ first: window.firstFrame, ...window.floor1m }));
    if (r.pixel[0] <= r.pixel[2]) throw new Error(`the million-triangle floor drew no sphere at the centre: ${r.pixel}`);
    times.push({ ...r, total: r.first - t0 - r.make });
    await page.close();
    await sleep(SETTLE_MS);
  }
  return median(times, (x) => x.total);
}

async function floor(browser, runs) {
  const times = [];
  for (let i = 0; i < runs; i++) {
    const page = await browser.context.newPage();
    const t0 = Date.now();
    await page.goto(FLOOR_PAGE);
    await page.waitForFunction(() => window.firstFrame > 0, null, { timeout: 60000 });
    times.push((await page.evaluate(() => window.firstFrame)) - t0);
    await page.close();
    await sleep(SETTLE_MS);
  }
  return median(times, (x) => x);
}

const jet = 'examples/jet.off';
const big = generate(1000000, path.join(OUT, 'large.off'));
const mid = generate(100000, path.join(OUT, 'mover-100k.off'));
const browser = await launch(1280, 800);
try {
  const load = () => loadavg().map((x) => x.toFixed(2)).join(', ');
  console.log(`Mover Tool benchmark (measured under load on a shared 2-core machine; load average ${load()})`);
  const sec = (ms) => `${(ms / 1000).toFixed(2)} s`;
  const mark = (x, k) => (x.marks[`mover:${k}`] === undefined ? '-' : sec(x.url + x.marks[`mover:${k}`]));
  const detail = (x) => `[URL printed ${sec(x.printed)}, page asked for ${sec(x.url)}, WebGL context ${mark(x, 'context')}, ` +
    `WebSocket open ${mark(x, 'ws-open')}, bundle parsed ${mark(x, 'bundle')}, bundle run ${mark(x, 'main')}, renderer ${mark(x, 'renderer')}, ` +
    `programs linked and drawn ${mark(x, 'warm')}, views built ${mark(x, 'views')}, welcome ${mark(x, 'welcome')}, ` +
    `geometry in ${mark(x, 'geometry')}, decoded ${mark(x, 'decoded')}, object built ${mark(x, 'object-built')}, drawn ${sec(x.drawn)}, ` +
    `its pixels ${sec(x.total)}; ` +
    `all from offc's start; programs linked: ${x.programs}; geometry frame ${x.perPolygon.toFixed(1)} bytes/polygon]`;
  const offcs = BEFORE ? [OFFC, BEFORE] : [OFFC];
  const label = (b) => (BEFORE ? (b === 0 ? ' (this offc)' : ' (OFFC_BEFORE)') : '');
  const f1 = await floor(browser, 3);
  const j = await firstFrame(browser, jet, 5, offcs);
  const f2 = await floor(browser, 3);
  const fl = Math.min(f1, f2);
  console.log(`  floor: chromium's own first WebGL frame (one program, one triangle, read back): ${sec(fl)} from asking for the page (median of 3, before and after the jet: ${sec(f1)}, ${sec(f2)})`);
  const fm = await floor1m(browser, 3);
  console.log(`  floor, 1M triangles: the same page drawing ${fm.triangles.toLocaleString('en')} triangles as the tool draws its object (not indexed, position and normal per corner, one light): ${sec(fm.total)} from asking for the page, less making them in script (median of 3; link ${sec(fm.link)}, upload ${sec(fm.upload)}, draw and read back ${sec(fm.draw)}: the floor of the tool's "drawn" to "its pixels")`);
  j.forEach((x, b) => console.log(`  first frame, jet${label(b)}: ${sec(x.total)} after offc mover starts (median of ${x.runs}; aim < 0.5 s; ${sec(x.total - x.url - fl)} above the floor)  ${detail(x)}`));
  const big1 = await firstFrame(browser, big, 3, offcs, 1);
  big1.forEach((x, b) => console.log(`  first frame, 1M polygons${label(b)}: ${sec(x.total)} after offc mover starts (median of ${x.runs}, after one open not counted; aim < 3 s)  ${detail(x)}`));
  console.log(`  load average after: ${load()}`);
} finally {
  await browser.close();
}
for (const f of [jet, mid, big]) process.stdout.write(execFileSync(MOVERBENCH, [f, f === big ? '5' : '20'], { encoding: 'utf8' }));
// The million polygons' open again on two threads, as offc mover opens it on this machine (its
// -j default: the processors online, here 2).
process.stdout.write(execFileSync(MOVERBENCH, [big, '5', '2'], { encoding: 'utf8' }));
