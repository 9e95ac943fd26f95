// mover.test.mjs - the Mover Tool in a real browser (Debian's chromium, driven by
// playwright-core, SwiftShader WebGL): what a person sees.  It opens examples/jet.off and a
// lit sphere, checks pixels against the lighting equation computed here by hand, toggles the
// bounding sphere, edits the mass in the panel, places a force by clicking the jet, saves,
// and checks the saved file with `offc lint` and against the exact expected text; then drags
// and turns a force with the 3-D gizmo, watches two tabs share one state, draws PNG and JPEG
// textures (and says why a missing or undecodable one is not drawn), and lights a sphere
// with a point and a spot light, every pixel against the equation.
// Screenshots go to $OUT (build/browser/).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, copyFileSync, rmSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { deflateSync } from 'node:zlib';
import path from 'node:path';
import { startMover, stopMover, launch, openPage, pixels, nextFrame, expected } from './lib.mjs';

const OFFC = process.env.OFFC || 'build/offc';
const OUT = process.env.OUT || 'build/browser';
const BACKGROUND = [0x1b, 0x1f, 0x27, 255];
const BOUNDING_SPHERE = [0x66, 0xc2, 0xff];

const SPHERE = `/* sphere.off - the browser test's lit sphere: one directional light, one material. */
defunits
    dimension meters
defend

defmaterial paint
    ambient 0.2 0.1 0.05
    diffuse 0.6 0.3 0.1
    specular 0.5 0.5 0.5
    shininess 10
defend

deflight sun
    color 1 1 1
    ambient 0 0 0
    position 1 1 0 0
defend

deflmodel scene
    ambient 0.2 0.2 0.2
defend

setlmodel scene
setlight sun
setmaterial paint
defsphere ball
    radius 1
    quality 2000
defend
`;

const quad = (material, textures) => `/* a textured quad facing +X, 2 m by 2 m, lit only by its emission */
defunits
    dimension meters
defend

defmaterial glow
    ambient 0 0 0
    diffuse 0 0 0
    specular 0 0 0
    emission ${material}
defend

${textures.map((t, i) => `deftexture skin${i} "${t}"`).join('\n')}
setmaterial glow
${textures.map((t, i) => `settexture skin${i}\ndefpoly 1 0 0 4 0 -1 ${-1 + 3 * i} 0 1 ${-1 + 3 * i} 0 1 ${1 + 3 * i} 0 -1 ${1 + 3 * i}`).join('\n')}
`;

// A point light and a spot light, attenuated, on one sphere (docs/mover.md's equation in full).
const LIGHTS = `/* lights.off - the browser test's sphere under a point light and a spot light. */
defunits
    dimension meters
defend

defmaterial paint
    ambient 0.3 0.2 0.1
    diffuse 0.5 0.4 0.3
    specular 0.4 0.4 0.4
    shininess 20
defend

deflight bulb
    color 1 0.9 0.8
    ambient 0.1 0.1 0.1
    position 2 1.5 1 1
defend

deflight torch
    color 0.3 0.5 1
    ambient 0 0 0
    position 3 0 -0.5 1
    spot_direction -1 0 0.2
    spot_exponent 6
    spot_cutoff 20
defend

deflmodel room
    ambient 0.1 0.1 0.1
    attenuation 0.8 0.1
    attenuation2 0.05
defend

setlmodel room
setlight bulb
setlight torch
setmaterial paint
defsphere ball
    radius 1
    quality 2000
defend
`;

// A PNG written here (2 x 2, RGB, left column one colour, right column another).
function png(w, h, pixel) {
  const crc = (buf) => { let c = ~0; for (const b of buf) { c ^= b; for (let k = 0; k < 8; k++) c = (c >>> 1) ^ (0xedb88320 & -(c & 1)); } return ~c >>> 0; };
  const chunk = (type, data) => {
    const out = Buffer.alloc(12 + data.length);
    out.writeUInt32BE(data.length, 0);
    out.write(type, 4, 'latin1');
    data.copy(out, 8);
    out.writeUInt32BE(crc(out.subarray(4, 8 + data.length)), 8 + data.length);
    return out;
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4); ihdr[8] = 8; ihdr[9] = 2;
  const raw = Buffer.alloc(h * (1 + 3 * w));
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) Buffer.from(pixel(x, y)).copy(raw, y * (1 + 3 * w) + 1 + 3 * x);
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
    chunk('IDAT', deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}
const PNG_LEFT = [200, 40, 40], PNG_RIGHT = [40, 40, 200];
const JPEG_LEFT = [40, 200, 40], JPEG_RIGHT = [200, 200, 40];
const UNTEXTURED = [0.4, 0.6, 0.8];

let dir, jet, sphere, original, mover, browser, page;
const errors = [];

before(async () => {
  mkdirSync(OUT, { recursive: true });
  dir = mkdtempSync(path.join(tmpdir(), 'offc-browser-'));
  jet = path.join(dir, 'jet.off');
  sphere = path.join(dir, 'sphere.off');
  copyFileSync('examples/jet.off', jet);
  writeFileSync(sphere, SPHERE);
  original = readFileSync(jet, 'utf8');
  browser = await launch(1280, 800);
  // The JPEG is the browser's own encoding (16 x 16, quality 1): nothing else here writes one.
  const enc = await browser.context.newPage();
  const jpeg = await enc.evaluate(([l, r]) => {
    const c = document.createElement('canvas');
    c.width = c.height = 16;
    const g = c.getContext('2d');
    g.fillStyle = `rgb(${l})`; g.fillRect(0, 0, 8, 16);
    g.fillStyle = `rgb(${r})`; g.fillRect(8, 0, 8, 16);
    return c.toDataURL('image/jpeg', 1).split(',')[1];
  }, [JPEG_LEFT, JPEG_RIGHT]);
  await enc.close();
  writeFileSync(path.join(dir, 'skin.png'), png(2, 2, (x) => (x === 0 ? PNG_LEFT : PNG_RIGHT)));
  writeFileSync(path.join(dir, 'skin.jpg'), Buffer.from(jpeg, 'base64'));
  // A PNG's signature and then nothing a decoder can read.
  writeFileSync(path.join(dir, 'broken.png'), Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), Buffer.alloc(64, 7)]));
  const files = { lights: LIGHTS, 'tex-png': quad('1 1 1', ['skin.png']), 'tex-jpeg': quad('1 1 1', ['skin.jpg']),
    'tex-bad': quad(UNTEXTURED.join(' '), ['missing.png', 'broken.png']) };
  for (const [name, text] of Object.entries(files)) writeFileSync(path.join(dir, `${name}.off`), text);
  mover = await startMover(OFFC, [jet, sphere, ...Object.keys(files).map((n) => path.join(dir, `${n}.off`))]);
  page = await openPage(browser.context, mover.url, errors);
});

after(async () => {
  if (browser) await browser.close();
  const code = mover ? await stopMover(mover) : 0;
  rmSync(dir, { recursive: true, force: true });
  assert.equal(code, 0, 'offc mover stops cleanly on SIGTERM');
});

const shot = (name) => page.screenshot({ path: path.join(OUT, name) });
const overlays = (on) => page.evaluate((v) => window.mover.setView({ grid: v, axes: v, forces: v, viewpointMarker: v }), on);

async function setView(changes) {
  const f = nextFrame(page);
  await page.evaluate((c) => window.mover.setView(c), changes);
  await f;
}

// The canvas's place in the window, for picking with window coordinates.
const canvasBox = () => page.evaluate(() => {
  const r = document.querySelector('#view canvas').getBoundingClientRect();
  return { x: r.left, y: r.top, w: r.width, h: r.height };
});

// Pixels of the view on the object's faces (away from edges), with what pick() says is there.
async function facePixels(step) {
  const box = await canvasBox();
  const pts = [];
  for (let y = step; y < box.h - step; y += step) for (let x = step; x < box.w - step; x += step) pts.push([x, y]);
  const hits = await page.evaluate(({ pts, box }) => pts.map(([x, y]) => {
    const here = window.mover.pick(box.x + x + 0.5, box.y + y + 0.5);
    if (!here) return null;
    // A face's interior: the same polygon two pixels either way.
    for (const [dx, dy] of [[2, 0], [-2, 0], [0, 2], [0, -2]]) {
      const p = window.mover.pick(box.x + x + dx + 0.5, box.y + y + dy + 0.5);
      if (!p || p.polygon !== here.polygon) return null;
    }
    return here;
  }), { pts, box });
  const rgba = await pixels(page, pts);
  return pts.map((p, i) => ({ x: p[0], y: p[1], hit: hits[i], rgba: rgba[i] }));
}

function assertLit(samples, doc, lightsFor, what) {
  const cam = samples.camera;
  const v = cam.direction.map((x) => -x);
  let checked = 0;
  for (const s of samples.points) {
    if (!s.hit) continue;
    const mat = doc.materials[s.hit.material] || { emission: [0, 0, 0], ambient: [0.2, 0.2, 0.2], diffuse: [0.8, 0.8, 0.8], specular: [0, 0, 0], shininess: 0 };
    const lights = lightsFor(s.hit, v);
    if (!lights) continue; // a pixel the caller leaves out (on the edge of a spot's cone)
    const want = expected(mat, doc.lmodels[0]?.ambient || [0.2, 0.2, 0.2], lights, s.hit.normal, v, s.hit.point);
    for (let k = 0; k < 3; k++)
      assert.ok(Math.abs(s.rgba[k] - want[k]) <= 3,
        `${what}: pixel (${s.x}, ${s.y}) is ${s.rgba.slice(0, 3)}, the equation gives ${want} (normal ${s.hit.normal})`);
    checked++;
  }
  return checked;
}

const doc = (i) => page.evaluate((k) => window.mover.store.docs[k], i);

// The warm-up (view3d.js) links, in the scene itself, every program the first frame draws
// with: the first frame waits for no compile (three.js keys a program by the scene's lights,
// so programs warmed in a scene of their own were linked again, and the warm-up, made before
// the drive view puts its lamp in the scene, has a lamp of its shape; the drive's empty
// shards mesh linked a Lambert program).  It runs before the other views are built.
test('the first frame links no program the warm-up had not linked', async () => {
  const p = await page.evaluate(() => ({ ...window.mover.programs(), first: window.mover.firstFramePrograms }));
  assert.equal(p.warm, 2, 'the warm-up links two programs: the lit one and the unlit one (lines and meshes alike)');
  assert.equal(p.first, p.warm, `the first frame had ${p.first} programs, the warm-up ${p.warm}`);
  const at = await page.evaluate(() => ['warm', 'views'].map((k) => performance.getEntriesByName(`mover:${k}`)[0]?.startTime));
  assert.ok(at[0] < at[1], `the warm-up at ${at[0]} ms, the views built at ${at[1]} ms`);
});

// The warm-up draws in every state the first frame draws in (view3d.js): SwiftShader builds
// a program's draw routines for each depth test and blending it is drawn with, so a state
// the warm-up did not draw in is compiled while the first frame waits.  Its draws are
// submitted (flushed) before the page goes on to build the views, and it clears nothing.
// And uPlot, whose module asks for the local time zone as it is evaluated, is evaluated only
// after the first frame (plots.js).  A page of its own, on a server of its own, with every
// draw and flush recorded from the page's start.
test('the warm-up draws in every state of the first frame, flushed; uPlot waits for the first frame', async () => {
  const m = await startMover(OFFC, [jet]);
  const p = await browser.context.newPage();
  try {
    await p.addInitScript(() => {
      const log = (window.drawLog = []);
      const P = WebGL2RenderingContext.prototype, ids = new WeakMap();
      let program = null, n = 0;
      const use = P.useProgram;
      P.useProgram = function (pr) { if (pr && !ids.has(pr)) ids.set(pr, ++n); program = pr; return use.call(this, pr); };
      for (const f of ['drawArrays', 'drawElements', 'clear', 'flush']) {
        const o = P[f];
        P[f] = function (...a) {
          const g = this;
          const blend = g.isEnabled(g.BLEND) ? ['SRC_RGB', 'DST_RGB', 'SRC_ALPHA', 'DST_ALPHA'].map((k) => g.getParameter(g[`BLEND_${k}`])).join('/') : 'none';
          const state = f === 'flush' || f === 'clear' ? f
            : `program ${ids.get(program)}, blending ${blend}, depth test ${g.isEnabled(g.DEPTH_TEST) ? g.getParameter(g.DEPTH_FUNC) : 'off'}, ` +
              `depth writes ${g.getParameter(g.DEPTH_WRITEMASK)}, culling ${g.isEnabled(g.CULL_FACE)}`;
          log.push({ f, state, at: performance.now() });
          return o.apply(this, a);
        };
      }
      const ro = Intl.DateTimeFormat.prototype.resolvedOptions;
      Intl.DateTimeFormat.prototype.resolvedOptions = function (...a) {
        if (!window.timeZoneAt) window.timeZoneAt = performance.now();
        return ro.apply(this, a);
      };
    });
    await p.goto(m.url);
    await p.waitForFunction(() => window.mover && window.mover.firstFrame > 0, null, { timeout: 60000 });
    const r = await p.evaluate(() => {
      const at = (k) => performance.getEntriesByName(`mover:${k}`)[0]?.startTime;
      return { log: window.drawLog, warm: at('warm'), first: at('first-frame'), timeZone: window.timeZoneAt };
    });
    const warm = r.log.filter((e) => e.at <= r.warm), first = r.log.filter((e) => e.at > r.warm && e.at <= r.first);
    const draws = (es) => new Set(es.filter((e) => e.f.startsWith('draw')).map((e) => e.state));
    const warmed = draws(warm), drawn = draws(first);
    assert.ok(drawn.size >= 3, `the first frame drew in ${[...drawn].join('; ')}`);
    for (const s of drawn) assert.ok(warmed.has(s), `the first frame draws in a state the warm-up did not: ${s} (warmed: ${[...warmed].join('; ')})`);
    const lastDraw = warm.map((e) => e.f.startsWith('draw')).lastIndexOf(true);
    assert.ok(lastDraw >= 0 && warm.slice(lastDraw).some((e) => e.f === 'flush'), 'the warm-up\'s draws are flushed before the views are built');
    assert.ok(!warm.some((e) => e.f === 'clear'), 'the warm-up clears nothing');
    assert.ok(r.timeZone === undefined || r.timeZone > r.first,
      `the local time zone asked for at ${r.timeZone} ms, before the first frame at ${r.first} ms`);
  } finally {
    await p.close();
    await stopMover(m);
  }
});

// The page is hidden (index.html's "booting") until its first frame with the object, and
// shown in the very task that draws it (main.js, show()): nothing of it is composited before,
// so the first frame's pixels do not wait behind the browser's compositing of the page as it
// is built.  A document that does not compile has no first frame: the page is shown with its
// panels and diagnostics at once.  Pages of their own, on servers of their own.
test('the page is shown in the task of its first frame, and at once when its document does not compile', async () => {
  const record = () => {
    window.booting = {};
    const mark = performance.mark.bind(performance);
    performance.mark = (name, ...more) => {
      const r = mark(name, ...more);
      const hidden = () => document.body.classList.contains('booting') && getComputedStyle(document.body).visibility === 'hidden';
      if (name === 'mover:views' || name === 'mover:first-frame' || name === 'mover:panels') window.booting[name] = hidden();
      if (name === 'mover:first-frame') queueMicrotask(() => { window.booting.afterFirstFrame = hidden(); });
      return r;
    };
  };
  const broken = path.join(dir, 'broken.off');
  writeFileSync(broken, 'defobj broken\n  this is not a statement\n');
  for (const [file, ok] of [[jet, true], [broken, false]]) {
    const m = await startMover(OFFC, [file]);
    const p = await browser.context.newPage();
    try {
      await p.addInitScript(record);
      await p.goto(m.url);
      await p.waitForFunction(() => window.booting && 'mover:panels' in window.booting, null, { timeout: 60000 });
      const r = await p.evaluate(() => ({ ...window.booting, first: window.mover.firstFrame,
        visible: getComputedStyle(document.body).visibility, diagnostics: document.querySelectorAll('#diagnostics li').length }));
      if (ok) {
        assert.ok(r.first > 0, 'the jet has a first frame');
        assert.equal(r['mover:views'], true, 'the page is hidden while the views are built');
        assert.equal(r['mover:first-frame'], true, 'the page is hidden as its first frame is drawn');
        assert.equal(r.afterFirstFrame, false, 'the page is shown in the task that drew its first frame');
      } else {
        assert.equal(r.first, 0, 'a document that does not compile has no first frame');
        assert.ok(r.diagnostics > 0, 'its diagnostics are listed');
      }
      assert.equal(r['mover:panels'], false, `${file}: the page is shown when its panels are built`);
      assert.equal(r.visible, 'visible', `${file}: the page is shown`);
    } finally {
      await p.close();
      await stopMover(m);
    }
  }
});

// The object's bounding sphere is made from the frame's vertices, each once (object_view.js):
// every corner is inside it, and where every vertex is a corner it is three.js's own.
test('the object\'s bounding sphere holds every corner; of the jet it is three.js\'s own', async () => {
  const s = await page.evaluate(() => window.mover.objectSphere());
  assert.ok(s.far <= s.ours[3] * (1 + 1e-6), `a corner ${s.far} from the centre, the radius ${s.ours[3]}`);
  for (let k = 0; k < 4; k++) assert.ok(Math.abs(s.ours[k] - s.three[k]) <= 1e-5 * s.three[3], `${s.ours} against three.js's ${s.three}`);
});

// boot.js makes the view's WebGL context as it runs, while the socket opens and the bundle
// loads; three.js draws with it.  The socket is the page's own, greeted by the server without
// a hello from the page: the welcome settles the hello's id 0.
test('the view draws with the WebGL context boot.js made', async () => {
  const r = await page.evaluate(() => {
    const at = (name) => performance.getEntriesByName(name)[0]?.startTime ?? Infinity;
    return { early: window.mover.earlyContext(), context: at('mover:context'), main: at('mover:main'),
      url: window.moverBoot.socket.url, welcome: window.mover.store.welcome?.id };
  });
  assert.ok(r.context < r.main, `the context made at ${r.context} ms, the bundle ran at ${r.main} ms`);
  assert.equal(r.early, true);
  assert.match(r.url, /\/\?hello=1&geometry=http$/);
  assert.equal(r.welcome, 0);
});

test('the jet from the front: its materials where it is, the background elsewhere', async () => {
  await overlays(false);
  await setView({ preset: 'front' });
  await shot('mover-jet-front-plain.png');
  const d = await doc(0);
  const samples = { points: await facePixels(4), camera: await page.evaluate(() => window.mover.camera()) };
  // No lights in the file: the viewer's lamp, a white directional light from the camera.
  const n = assertLit(samples, d, (hit, v) => [{ dir: v, color: [1, 1, 1], ambient: [0, 0, 0] }], 'jet, front');
  assert.ok(n >= 20, `only ${n} pixels on the jet's faces`);
  // Every eighth of the empty points (each costs 25 picks): well over a hundred.
  const empty = samples.points.filter((s) => !s.hit).filter((s, i) => i % 8 === 0);
  const far = await page.evaluate((pts) => pts.filter(([x, y]) => {
    const r = document.querySelector('#view canvas').getBoundingClientRect();
    for (let dy = -8; dy <= 8; dy += 4) for (let dx = -8; dx <= 8; dx += 4) if (window.mover.pick(r.left + x + dx, r.top + y + dy)) return false;
    return true;
  }), empty.map((s) => [s.x, s.y]));
  assert.ok(far.length > 100);
  const bg = await pixels(page, far);
  for (let i = 0; i < far.length; i++) assert.deepEqual(bg[i], BACKGROUND, `pixel ${far[i]} should be background`);
  await overlays(true);
  await setView({ preset: 'front' });
  await shot('mover-jet-front.png');
  await setView({ preset: 'side' });
  await shot('mover-jet-side.png');
});

test("the jet from its own viewpoint (setviewpoint, looking along +X)", async () => {
  await overlays(false);
  await setView({ preset: 'viewpoint' });
  await shot('mover-jet-viewpoint.png');
  const cam = await page.evaluate(() => window.mover.camera());
  const d = await doc(0);
  const vp = d.physics.fields.find((f) => f.field === 'setviewpoint').value;
  assert.deepEqual(cam.position.map((x) => Math.round(x * 1e6) / 1e6), vp);
  assert.ok(cam.direction[0] > 0.999999, 'looking along +X');
  const samples = { points: await facePixels(24), camera: cam };
  const n = assertLit(samples, d, (hit, v) => [{ dir: v, color: [1, 1, 1], ambient: [0, 0, 0] }], 'jet, own viewpoint');
  assert.ok(n >= 10, `only ${n} pixels of the jet seen from its viewpoint`);
  await overlays(true);
});

test('the bounding sphere, toggled, is drawn', async () => {
  await setView({ preset: 'three-quarter', sphere: false });
  const count = () => page.evaluate((want) => {
    const c = document.querySelector('#view canvas');
    const gl = c.getContext('webgl2');
    const px = new Uint8Array(c.width * c.height * 4);
    gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) if (px[i] === want[0] && px[i + 1] === want[1] && px[i + 2] === want[2]) n++;
    return n;
  }, BOUNDING_SPHERE);
  assert.equal(await count(), 0);
  await setView({ sphere: true });
  const n = await count();
  assert.ok(n > 500, `the bounding sphere's colour on ${n} pixels`);
  await shot('mover-jet-bounding-sphere.png');
  await setView({ sphere: false });
  await shot('mover-jet.png');
});

// Waits for the server's next state of document 0.
const nextRevision = async (rev) => page.waitForFunction((r) => window.mover.store.docs[0].revision > r, rev, { timeout: 30000 });

test('editing the mass in the panel changes the server\'s object', async () => {
  const rev = (await doc(0)).revision;
  const input = page.locator('[data-field="mass_amount"] input');
  await input.fill('17500');
  await input.press('Enter');
  await nextRevision(rev);
  const info = await page.evaluate(() => window.mover.request({ type: 'info', doc: 0 }));
  assert.equal(info.info.mass, 17500);
  assert.equal(info.info.inertia[0][0], 35000, 'the jet gives its inertia: a new mass does not change it');
  const d = await doc(0);
  const line = original.slice(0, original.indexOf('    mass_amount 16000.0\n')).split('\n').length;
  assert.deepEqual(d.changed_lines, [[line, line]]);
});

test('a new force placed by clicking the jet, then saved: lint-clean, exactly the expected lines', async () => {
  let rev = (await doc(0)).revision;
  await page.getByText('add force', { exact: true }).click();
  await nextRevision(rev);
  await page.waitForFunction(() => window.mover.store.selection.force === 'new_force');
  await page.locator('.lil-gui select').filter({ has: page.locator('option', { hasText: 'place origin by clicking the surface' }) })
    .selectOption({ label: 'place origin by clicking the surface' });
  await setView({ preset: 'top' });
  // A pixel on the jet seen from above: the middle of the view (the fuselage).
  const box = await canvasBox();
  let target = null;
  for (let dy = 0; dy < 40 && !target; dy += 4) {
    const p = await page.evaluate(({ x, y }) => window.mover.pick(x, y), { x: box.x + box.w / 2, y: box.y + box.h / 2 + dy });
    if (p) target = { x: box.x + box.w / 2, y: box.y + box.h / 2 + dy, point: p.point };
  }
  assert.ok(target, 'a point of the jet under the middle of the view');
  rev = (await doc(0)).revision;
  await page.mouse.click(target.x, target.y);
  await nextRevision(rev);
  const f = (await doc(0)).forces.find((x) => x.name === 'new_force');
  const origin = f.fields.find((x) => x.field === 'force_origin').value;
  for (let k = 0; k < 3; k++) assert.ok(Math.abs(origin[k] - target.point[k]) < 1e-9);
  await shot('mover-jet-new-force.png');
  // The README's picture: the jet with its forces, the new one selected.
  await page.setViewportSize({ width: 1100, height: 680 });
  await setView({ preset: 'three-quarter', box: true });
  await shot('mover-readme.png');
  await page.setViewportSize({ width: 1280, height: 800 });
  await setView({ box: false });
  await page.getByText('save', { exact: true }).click();
  await page.waitForFunction(() => /^saved /.test(document.getElementById('status').textContent), null, { timeout: 30000 });
  const saved = readFileSync(jet, 'utf8');
  const rudderEnd = '    force_magnitude_constraints -5000.0 5000.0\ndefend\n';
  const at = original.indexOf(rudderEnd) + rudderEnd.length;
  const want = (original.slice(0, at) +
    `\ndefforce new_force\n    force_origin ${origin.map(String).join(' ')}\n    force_direction 1 0 0\n    force_magnitude 0\ndefend\n` +
    original.slice(at)).replace('    mass_amount 16000.0\n', '    mass_amount 17500\n');
  if (saved !== want) {
    writeFileSync(path.join(dir, 'want.off'), want);
    const d = spawnSync('diff', ['-u', path.join(dir, 'want.off'), jet], { encoding: 'utf8' });
    assert.fail(`the saved file differs from the expected text:\n${d.stdout}`);
  }
  const lint = spawnSync(OFFC, ['lint', jet], { encoding: 'utf8' });
  assert.equal(lint.status, 0, lint.stderr);
  assert.match(lint.stdout + lint.stderr, /0 errors, 0 warnings/);
});

// The force's field as the server last sent it.
const forceField = async (name, field) => (await doc(0)).forces.find((x) => x.name === name).fields.find((x) => x.field === field).value;

// Moves the pointer along `points` until the gizmo says an axis of `axes` is under it.
async function hoverGizmo(points, axes) {
  for (const [x, y] of points) {
    await page.mouse.move(x, y);
    const a = await page.evaluate(() => window.mover.gizmoAxis());
    if (axes.includes(a)) return { x, y, axis: a };
  }
  return null;
}

async function drag(from, to) {
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move((from.x + to.x) / 2, (from.y + to.y) / 2, { steps: 4 });
  await page.mouse.move(to.x, to.y, { steps: 4 });
  await page.mouse.up();
}

test('the gizmo drags a force\'s origin along X: the server has the new origin', async () => {
  await page.evaluate(() => window.mover.select('force', 'new_force'));
  await page.locator('.lil-gui select').filter({ has: page.locator('option', { hasText: 'move origin' }) })
    .selectOption({ label: 'move origin' });
  await page.waitForFunction(() => window.mover.store.gizmo === 'move');
  await setView({ preset: 'three-quarter', forces: false });
  const o = await forceField('new_force', 'force_origin');
  // The X arrow of the gizmo: along the screen's image of +X from the origin.
  const [x0, y0] = await page.evaluate((p) => window.mover.toScreen(p), o);
  const [x1, y1] = await page.evaluate((p) => window.mover.toScreen([p[0] + 1, p[1], p[2]]), o);
  const len = Math.hypot(x1 - x0, y1 - y0), ux = (x1 - x0) / len, uy = (y1 - y0) / len;
  const along = Array.from({ length: 40 }, (_, i) => [x0 + ux * (8 + 4 * i), y0 + uy * (8 + 4 * i)]);
  const at = await hoverGizmo(along, ['X']);
  assert.ok(at, 'the gizmo\'s X arrow under the pointer somewhere along +X from the origin');
  const rev = (await doc(0)).revision;
  await drag(at, { x: at.x + ux * 80, y: at.y + uy * 80 });
  await nextRevision(rev);
  const moved = await forceField('new_force', 'force_origin');
  assert.ok(moved[0] - o[0] > 0.01, `the origin moved along +X: ${o} -> ${moved}`);
  assert.ok(Math.abs(moved[1] - o[1]) < 1e-9 && Math.abs(moved[2] - o[2]) < 1e-9, `only along X: ${o} -> ${moved}`);
  // The text says so too: the force's origin line is the new one.
  const line = `force_origin ${moved.map(String).join(' ')}`;
  await page.evaluate(() => window.mover.request({ type: 'get', doc: 0 }));
  await page.waitForFunction((l) => JSON.stringify(window.mover.store.sources[0]).includes(l), line, { timeout: 20000 });
  await shot('mover-jet-gizmo-move.png');
});

test('the gizmo turns a force\'s direction about Y: the server has the new direction', async () => {
  const drawn = nextFrame(page);
  await page.locator('.lil-gui select').filter({ has: page.locator('option', { hasText: 'rotate direction' }) })
    .selectOption({ label: 'rotate direction' });
  await page.waitForFunction(() => window.mover.store.gizmo === 'rotate');
  await drawn;
  const o = await forceField('new_force', 'force_origin');
  const d0 = await forceField('new_force', 'force_direction');
  assert.deepEqual(d0, [1, 0, 0]);
  const [x0, y0] = await page.evaluate((p) => window.mover.toScreen(p), o);
  // The Y ring lies in the XZ plane round the origin: look for it along rays from the origin.
  const rays = [];
  for (let r = 20; r < 240; r += 5) for (let a = 0; a < 16; a++) rays.push([x0 + r * Math.cos((a * Math.PI) / 8), y0 + r * Math.sin((a * Math.PI) / 8)]);
  const at = await hoverGizmo(rays, ['Y']);
  assert.ok(at, 'the gizmo\'s Y ring under the pointer');
  // Dragged across the ring: a turn about Y.
  const rx = at.x - x0, ry = at.y - y0, rl = Math.hypot(rx, ry);
  const rev = (await doc(0)).revision;
  await drag(at, { x: at.x - (ry / rl) * 60, y: at.y + (rx / rl) * 60 });
  await nextRevision(rev);
  const d = await forceField('new_force', 'force_direction');
  assert.ok(Math.abs(Math.hypot(...d) - 1) < 1e-5, `a unit direction: ${d}`);
  assert.ok(Math.abs(d[1]) < 1e-6, `turned about Y only: ${d}`);
  assert.ok(d[0] < Math.cos((5 * Math.PI) / 180), `turned by more than 5 degrees: ${d}`);
  await shot('mover-jet-gizmo-rotate.png');
  await page.evaluate(() => window.mover.gizmo('off'));
  await setView({ forces: true });
});

test('two tabs see the same state: an edit in either is in both', async () => {
  const tab = await browser.context.newPage();
  tab.on('pageerror', (e) => errors.push(`tab 2: ${e.message}`));
  tab.on('console', (m) => { if (m.type() === 'error') errors.push(`tab 2 console: ${m.text()}`); });
  // The cookie the first visit set lets the second in without the token.
  await tab.goto(new URL(mover.url).origin + '/');
  await tab.waitForFunction(() => window.mover && window.mover.firstFrame > 0, null, { timeout: 60000 });
  const same = async () => {
    const [a, b] = await Promise.all([page, tab].map((p) => p.evaluate(() => JSON.stringify(window.mover.store.docs[0]))));
    assert.equal(a, b, 'the two tabs hold the same state of the jet');
  };
  await same();
  const mass = async (p) => p.evaluate(() => window.mover.store.docs[0].physics.fields.find((f) => f.field === 'mass_amount').value[0]);
  let rev = (await doc(0)).revision;
  // Both tabs: under load the one that made the edit may have its own broadcast after the other.
  const seen = Promise.all([tab, page].map((p) => p.waitForFunction((r) => window.mover.store.docs[0].revision > r, rev, { timeout: 30000 })));
  await page.evaluate(() => window.mover.actions.setField('defphysics', null, 'mass_amount', [18250]));
  await seen;
  assert.equal(await mass(tab), 18250);
  await same();
  rev = (await doc(0)).revision;
  await tab.evaluate(() => window.mover.actions.undo());
  await Promise.all([nextRevision(rev), tab.waitForFunction((r) => window.mover.store.docs[0].revision > r, rev, { timeout: 30000 })]);
  assert.equal(await mass(page), 17500, 'the undo in the second tab is in the first');
  await same();
  await tab.close();
});

// The view of a document, straight on from the front, with nothing over it.
async function showDoc(i) {
  await page.selectOption('#doc-select', String(i));
  await page.waitForFunction((k) => window.mover.store.current === k && window.mover.store.geometry[k], i);
  await overlays(false);
  await setView({ preset: 'front' });
}

// Texel colours over a quad facing +X: the box projection lays the image's width along Z
// (docs/mover.md), u = (z - zmin) / (zmax - zmin), repeating; an image of two columns.
async function texturedPixels(i, left, right, tolerance, what) {
  await showDoc(i);
  const d = await doc(i);
  assert.equal(d.textures[0].ok, true, `${what}: the server reads the image`);
  const samples = await facePixels(16);
  const zmin = d.physics.box_min[2], zs = d.physics.box_max[2] - zmin;
  let n = [0, 0];
  for (const s of samples) {
    if (!s.hit) continue;
    const u = (s.hit.point[2] - zmin) / zs;
    if (Math.abs(u - 0.5) < 0.1 || u < 0.05 || u > 0.95) continue; // not on an edge between texels
    const want = u < 0.5 ? left : right;
    for (let k = 0; k < 3; k++)
      assert.ok(Math.abs(s.rgba[k] - want[k]) <= tolerance, `${what}: pixel (${s.x}, ${s.y}) at u ${u.toFixed(3)} is ${s.rgba.slice(0, 3)}, the texel ${want}`);
    n[u < 0.5 ? 0 : 1]++;
  }
  assert.ok(n[0] > 50 && n[1] > 50, `${what}: ${n[0]} and ${n[1]} pixels checked on either column`);
}

test('a PNG texture drawn: each pixel is its texel (the emission of 1 times the image)', async () => {
  await texturedPixels(3, PNG_LEFT, PNG_RIGHT, 3, 'PNG');
  await shot('mover-texture-png.png');
});

test('a JPEG texture drawn: each pixel is its texel, within the encoding\'s error', async () => {
  await texturedPixels(4, JPEG_LEFT, JPEG_RIGHT, 8, 'JPEG');
  await shot('mover-texture-jpeg.png');
});

test('a missing and an undecodable texture: each says why, its polygon drawn untextured', async () => {
  await showDoc(5);
  const d = await doc(5);
  assert.equal(d.textures[0].ok, false);
  assert.match(d.textures[0].message, /missing\.png.*No such file or directory/);
  const items = page.locator('#diagnostics li.texture');
  await page.waitForFunction(() => document.querySelectorAll('#diagnostics li.texture').length === 2, null, { timeout: 20000 })
    .catch(() => {});
  const texts = await items.allTextContents();
  assert.equal(texts.length, 2, `two textures said not drawn: ${JSON.stringify(texts)} ${JSON.stringify(await page.evaluate(() => [window.mover.store.textureErrors, window.mover.store.textures[5]?.length]))}`);
  assert.match(texts[0], /^texture not drawn: .*missing\.png.*No such file or directory/);
  assert.match(texts[1], /^texture not drawn: the browser cannot decode texture 'broken\.png'/);
  // Drawn again without the image that failed (the view rebuilt when it did).
  await page.waitForFunction(() => window.mover.rendered() > 0);
  const want = UNTEXTURED.map((x) => Math.round(x * 255));
  let n = 0;
  for (const s of await facePixels(16)) {
    if (!s.hit) continue;
    assert.deepEqual(s.rgba.slice(0, 3), want, `pixel (${s.x}, ${s.y}) is the untextured emission`);
    n++;
  }
  assert.ok(n > 100, `${n} pixels of the two quads`);
  await shot('mover-texture-missing.png');
});

test('a sphere under a point and a spot light: every pixel within 3 levels of the equation', async () => {
  await showDoc(2);
  const d = await doc(2);
  const [bulb, torch] = d.lights;
  const lm = d.lmodels[0];
  assert.deepEqual(lm.attenuation, [0.8, 0.1, 0.05]);
  assert.equal(torch.position[3], 1);
  const cutoff = torch.spot_cutoff;
  assert.ok(Math.abs(cutoff - (20 * Math.PI) / 180) < 1e-12);
  const lights = [
    { pos: bulb.position.slice(0, 3), att: lm.attenuation, color: bulb.color, ambient: bulb.ambient },
    { pos: torch.position.slice(0, 3), att: lm.attenuation, color: torch.color, ambient: torch.ambient,
      spot: { dir: torch.spot_direction, exponent: torch.spot_exponent, cutoff } },
  ];
  const samples = { points: await facePixels(16), camera: await page.evaluate(() => window.mover.camera()) };
  let inCone = 0;
  const n = assertLit(samples, d, (hit) => {
    // Pixels within a hair of the cone's edge are left out: there the light is on or off.
    const L = torch.position.slice(0, 3).map((x, k) => x - hit.point[k]);
    const l = Math.hypot(...L), s = Math.hypot(...torch.spot_direction);
    const sd = -(L[0] * torch.spot_direction[0] + L[1] * torch.spot_direction[1] + L[2] * torch.spot_direction[2]) / (l * s);
    if (Math.abs(sd - Math.cos(cutoff)) < 0.01) return null;
    if (sd > Math.cos(cutoff)) inCone++;
    return lights;
  }, 'point and spot');
  assert.ok(n >= 300, `only ${n} pixels of the sphere checked`);
  assert.ok(inCone >= 20, `only ${inCone} pixels inside the spot's cone`);
  await shot('mover-sphere-point-spot.png');
  await overlays(true);
});

test('a sphere lit by one light: every pixel within 3 levels of the equation', async () => {
  await page.selectOption('#doc-select', '1');
  await page.waitForFunction(() => window.mover.store.current === 1 && window.mover.store.geometry[1]);
  await overlays(false);
  await setView({ preset: 'front' });
  const d = await doc(1);
  const light = d.lights[0];
  assert.deepEqual(light.position, [1, 1, 0, 0]);
  const samples = { points: await facePixels(12), camera: await page.evaluate(() => window.mover.camera()) };
  const n = assertLit(samples, d, () => [{ dir: light.position.slice(0, 3), color: light.color, ambient: light.ambient }], 'lit sphere');
  assert.ok(n >= 100, `only ${n} pixels of the sphere checked`);
  // The brightest pixel is where N.H is largest: near N = H, lit by diffuse and specular.
  const best = Math.max(...samples.points.filter((s) => s.hit).map((s) => s.rgba[0]));
  assert.ok(best > 200, `a highlight (brightest red ${best})`);
  await overlays(true);
  await shot('mover-sphere-lit.png');
});

// The geometry frame, version 2 (docs/mover-protocol.md): a quad's four vertices once each and
// its two triangles as 16-bit indices, expanded by the page into each corner's position and the
// polygon's normal; then the same bytes altered, each way a frame can be wrong, refused.
test('the geometry frame decoded: shared vertices and an index buffer, each corner its polygon\'s normal', async () => {
  const g = await page.evaluate(() => {
    const x = window.mover.store.geometry[3];
    return { ntri: x.ntri, npoly: x.npoly, nvert: x.nvert, indexType: x.index.constructor.name, index: Array.from(x.index),
      vertices: Array.from(x.vertices), positions: Array.from(x.positions), normals: Array.from(x.normals),
      polyFirst: Array.from(x.polyFirst), thresholds: Array.from(x.thresholds), bytes: x.vertices.buffer.byteLength };
  });
  assert.deepEqual([g.ntri, g.npoly, g.nvert, g.indexType], [2, 1, 4, 'Uint16Array']);
  assert.deepEqual(g.vertices, [0, -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1]);
  assert.deepEqual(g.index, [0, 1, 2, 0, 2, 3]);
  assert.deepEqual(g.positions, [0, -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, -1, 0, 1, 1, 0, -1, 1]);
  assert.deepEqual(g.normals, [32767, 0, 0, 32767, 0, 0, 32767, 0, 0, 32767, 0, 0, 32767, 0, 0, 32767, 0, 0]);
  assert.deepEqual(g.polyFirst, [0, 2]);
  assert.deepEqual(g.thresholds, [Infinity, Infinity]);
  // Header 64, vertices 48, indices 12, normal 6 + 2, one size run 8, one threshold run 12,
  // one run 24, one light set's offsets 8.
  assert.equal(g.bytes, 64 + 48 + 12 + 8 + 8 + 12 + 24 + 8);
  const refused = await page.evaluate(() => {
    const buf = window.mover.store.geometry[3].vertices.buffer;
    const attempt = (change) => {
      const b = buf.slice(0);
      const u8 = new Uint8Array(b), u32 = new Uint32Array(b);
      const out = change(b, u8, u32);
      try { window.mover.decodeGeometry(out || b); return 'decoded'; } catch (e) { return e.message; }
    };
    return {
      same: attempt(() => {}),
      version: attempt((b, u8, u32) => { u32[1] = 1; }),
      width: attempt((b, u8, u32) => { u32[11] = 3; }),
      index: attempt((b, u8) => { new Uint16Array(b, 64 + 48, 6)[4] = 4; }),
      sizes: attempt((b, u8, u32) => { u32[(64 + 48 + 12 + 8) / 4] = 2; }),
      short: attempt((b) => b.slice(0, b.byteLength - 4)),
    };
  });
  assert.deepEqual(refused, {
    same: 'decoded',
    version: 'not a version 2 geometry frame',
    width: 'geometry frame: index width 3',
    index: 'geometry frame: an index past the vertices',
    sizes: 'geometry frame: more polygons in the size runs than in the header',
    short: 'geometry frame: 180 bytes, expected 184',
  });
});

test('no console errors', () => {
  assert.deepEqual(errors, []);
});
