// mover.test.mjs - the Mover Tool in a real browser (Debian's chromium, driven by
// playwright-core, SwiftShader WebGL): what a person sees.  It opens examples/jet.off and a
// lit sphere, checks pixels against the lighting equation computed here by hand, toggles the
// bounding sphere, edits the mass in the panel, places a force by clicking the jet, saves,
// and checks the saved file with `offc lint` and against the exact expected text.
// Screenshots go to $OUT (build/browser/).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, copyFileSync, rmSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { startMover, stopMover, launch, openPage, pixels, nextFrame } from './lib.mjs';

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
  mover = await startMover(OFFC, [jet, sphere]);
  browser = await launch(1280, 800);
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

// Hand-computed fixed-function colour (docs/mover.md): one infinite viewer along v.
function expected(mat, lmodelAmbient, lights, n, v) {
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const norm = (a) => { const l = Math.hypot(...a); return a.map((x) => x / l); };
  const N = norm(n), V = norm(v);
  const c = [0, 1, 2].map((k) => mat.emission[k] + lmodelAmbient[k] * mat.ambient[k]);
  for (const L0 of lights) {
    const L = norm(L0.dir);
    const nl = dot(N, L);
    const H = norm([L[0] + V[0], L[1] + V[1], L[2] + V[2]]);
    const spec = nl > 0 ? Math.pow(Math.max(dot(N, H), 0), mat.shininess || 0) : 0;
    for (let k = 0; k < 3; k++)
      c[k] += L0.ambient[k] * mat.ambient[k] + Math.max(nl, 0) * L0.color[k] * mat.diffuse[k] + spec * L0.color[k] * mat.specular[k];
  }
  return c.map((x) => Math.round(Math.min(Math.max(x, 0), 1) * 255));
}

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
    const want = expected(mat, doc.lmodels[0]?.ambient || [0.2, 0.2, 0.2], lightsFor(s.hit, v), s.hit.normal, v);
    for (let k = 0; k < 3; k++)
      assert.ok(Math.abs(s.rgba[k] - want[k]) <= 3,
        `${what}: pixel (${s.x}, ${s.y}) is ${s.rgba.slice(0, 3)}, the equation gives ${want} (normal ${s.hit.normal})`);
    checked++;
  }
  return checked;
}

const doc = (i) => page.evaluate((k) => window.mover.store.docs[k], i);

test('the jet from the front: its materials where it is, the background elsewhere', async () => {
  await overlays(false);
  await setView({ preset: 'front' });
  await shot('mover-jet-front-plain.png');
  const d = await doc(0);
  const samples = { points: await facePixels(4), camera: await page.evaluate(() => window.mover.camera()) };
  // No lights in the file: the viewer's lamp, a white directional light from the camera.
  const n = assertLit(samples, d, (hit, v) => [{ dir: v, color: [1, 1, 1], ambient: [0, 0, 0] }], 'jet, front');
  assert.ok(n >= 20, `only ${n} pixels on the jet's faces`);
  const empty = samples.points.filter((s) => !s.hit);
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

test('no console errors', () => {
  assert.deepEqual(errors, []);
});
