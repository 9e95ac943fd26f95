// drive.test.mjs - the test drive in a real browser (Debian's chromium through playwright-core,
// SwiftShader WebGL): what a person sees and does.  It opens the jet, holds full throttle by
// the keyboard for two simulated seconds and pulls the stick, and checks every state the page
// was streamed against `offc sim --script` replaying the drive (bit for bit) and against
// `offc sim --control` with the same controls at the same times; pause stops simulated time;
// reset returns to the initial state; a plot shows a series of the right length; the chase and
// cockpit cameras and the HUD render; an explosion on the breakable cube breaks a polygon and
// draws its shards; the exported CSV is offc sim's.  Screenshots go to $OUT (build/browser/).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, writeFileSync, copyFileSync, rmSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { startMover, stopMover, launch, openPage, pixels } from './lib.mjs';

const OFFC = process.env.OFFC || 'build/offc';
const OUT = process.env.OUT || 'build/browser';
const BACKGROUND = [0x1b, 0x1f, 0x27];
const DEG = 57.295779513082320876798154814105; // as offc sim turns radians into degrees

let dir, jet, cube, mover, browser, page;
const errors = [];

before(async () => {
  mkdirSync(OUT, { recursive: true });
  dir = mkdtempSync(path.join(tmpdir(), 'offc-drive-'));
  jet = path.join(dir, 'jet.off');
  cube = path.join(dir, 'breakable_cube.off');
  copyFileSync('examples/jet.off', jet);
  copyFileSync('examples/breakable_cube.off', cube);
  mover = await startMover(OFFC, [jet, cube]);
  browser = await launch(1280, 800);
  page = await openPage(browser.context, mover.url, errors);
  await page.waitForFunction(() => window.mover.store.state && window.mover.store.drive?.objects?.length, null, { timeout: 60000 });
  // Every frame the page is streamed, kept for the comparison with offc sim.
  await page.evaluate(() => {
    window.__frames = [];
    window.mover.subscribe((what) => {
      if (what !== 'state') return;
      const f = window.mover.store.state, d = f?.detail?.find((x) => x.index === 0);
      if (!f || !d || f.revision !== (window.mover.store.drive.revision >>> 0)) return;
      window.__frames.push({ step: f.step, position: Array.from(f.poses.slice(0, 3)), euler: d.euler, velocity: d.velocity,
        angular: d.angular });
    });
  });
});

after(async () => {
  if (browser) await browser.close();
  const code = mover ? await stopMover(mover) : 0;
  rmSync(dir, { recursive: true, force: true });
  assert.equal(code, 0, 'offc mover stops cleanly on SIGTERM');
});

const shot = (name) => page.screenshot({ path: path.join(OUT, name) });
const state = () => page.evaluate(() => {
  const f = window.mover.store.state;
  return { step: f.step, end: f.end, playing: f.playing, position: Array.from(f.poses.slice(0, 3)),
    velocity: f.detail.find((x) => x.index === 0)?.velocity };
});
const waitStep = (pred, arg) => page.waitForFunction(pred, arg, { timeout: 60000 });

function offc(args) {
  const r = spawnSync(OFFC, args, { encoding: 'utf8', maxBuffer: 1 << 28 });
  assert.equal(r.status, 0, `offc ${args.join(' ')}: ${r.stderr}`);
  return r.stdout;
}

// offc sim's CSV as rows: {t, step, values[12]}.
function rows(csv, dt) {
  return csv.trim().split('\n').slice(1).map((l) => {
    const f = l.split(',');
    return { t: f[0], step: Math.round(Number(f[0]) / dt), values: f.slice(2).map(Number) };
  });
}

test('hold full throttle by the keyboard for two simulated seconds and pull the stick: the streamed states are offc sim\'s', async () => {
  await page.evaluate(() => window.mover.drive.reset());
  await waitStep(() => window.mover.store.state.step === 0 && !window.mover.store.state.playing);
  await page.evaluate(() => { window.__frames = []; });
  await page.evaluate(() => window.mover.drive.play());
  // W: the throttle forward, held past its end (the HUD shows it clamped) ...
  await page.keyboard.down('KeyW');
  await waitStep(() => window.mover.store.state.step >= 200);
  // ... and the stick pulled back (the arrow down), for a moment.
  await page.keyboard.down('ArrowDown');
  await page.waitForTimeout(400);
  await page.keyboard.up('ArrowDown');
  await waitStep(() => window.mover.store.state.step >= 320);
  await page.keyboard.up('KeyW');
  await page.evaluate(() => window.mover.drive.pause());
  await waitStep(() => !window.mover.store.state.playing);
  const s = await state();
  assert.ok(s.step >= 320);
  await shot('drive-hud.png');
  // The HUD says the throttle is clamped, in red, over the view.
  const hud = await page.evaluate(() => document.getElementById('hud').innerText);
  assert.match(hud, /throttle x\s+0\.100 m \(clamped\)/);
  assert.match(hud, /speed \d+\.\d m\/s/);
  const box = await page.evaluate(() => { const r = document.getElementById('hud').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; });
  const canvas = await page.evaluate(() => { const r = document.querySelector('#view canvas').getBoundingClientRect(); return [r.left, r.top]; });
  assert.ok(box[2] > 200 && box[3] > 100, 'the HUD is drawn');
  void canvas;

  const exp = await page.evaluate(() => window.mover.drive.exportAs('script', 1));
  const scriptPath = path.join(dir, 'drive.offdrive');
  writeFileSync(scriptPath, exp.text);
  assert.equal(exp.steps, s.step);
  // offc sim replays the script: every step's state, bit for bit, is what the page was streamed.
  const replay = rows(offc(['sim', '--script', scriptPath, '--every', '1', jet]), 0.01);
  assert.equal(replay.length, s.step + 1);
  const frames = await page.evaluate(() => window.__frames);
  assert.ok(frames.length > 50, `${frames.length} frames streamed`);
  let compared = 0;
  for (const f of frames) {
    const r = replay[f.step];
    assert.equal(r.step, f.step);
    const want = [...f.position, ...f.euler.map((x) => x * DEG), ...f.velocity, ...f.angular].map((x) => x + 0);
    for (let k = 0; k < 12; k++)
      assert.ok(Object.is(r.values[k] + 0, want[k]) || r.values[k] === want[k],
        `step ${f.step}, column ${k}: offc sim ${r.values[k]}, streamed ${want[k]}`);
    compared++;
  }
  assert.ok(compared > 50);
  // The same controls at the same times, as --control options (rotations in degrees): the same
  // motion, to the rounding that degrees cost.
  const events = exp.text.split('\n').filter((l) => l.startsWith('@'));
  assert.ok(events.length >= 5, `${events.length} control moves recorded`);
  const opts = [];
  for (const l of events) {
    const [at, kind, target, part, x, y, z] = l.split(' ');
    assert.equal(kind, 'control');
    const name = target.split('/')[1];
    const v = [x, y, z].map(Number);
    opts.push('--control', part === 'translation' ? `${name}.trans=${v.join(',')}${at}` : `${name}.rot=${v.map((a) => a * DEG).join(',')}${at}`);
    if (l.split(' ').length > 7) {
      const w = l.split(' ').slice(8, 11).map(Number);
      opts.push('--control', `${name}.rot=${w.map((a) => a * DEG).join(',')}${at}`);
    }
  }
  const sim = rows(offc(['sim', jet, '--duration', String(s.step / 100), '--every', '1', ...opts]), 0.01);
  const last = frames[frames.length - 1];
  const r = sim[last.step];
  for (let k = 0; k < 3; k++) assert.ok(Math.abs(r.values[k] - last.position[k]) < 1e-6, `position ${k}: ${r.values[k]} vs ${last.position[k]}`);
  assert.ok(last.velocity[0] > 150, 'full throttle sped it up');
  assert.ok(Math.max(...frames.map((f) => f.euler[2])) > 0.01, 'the stick pulled the nose up');
  // The exported CSV is offc sim's, byte for byte.
  const csv = await page.evaluate(() => window.mover.drive.exportAs('csv', 10));
  assert.equal(csv.text, offc(['sim', '--script', scriptPath, '--every', '10', jet]));
  assert.match(csv.replay, /^offc sim --script drive\.offdrive --every 10 /);
});

test('pause stops simulated time; reset returns to the initial state', async () => {
  await page.evaluate(() => window.mover.drive.play());
  await waitStep(() => window.mover.store.state.playing && window.mover.store.state.step > 330);
  await page.evaluate(() => window.mover.drive.pause());
  await waitStep(() => !window.mover.store.state.playing);
  const a = await state();
  await page.waitForTimeout(600);
  const b = await state();
  assert.equal(b.step, a.step);
  assert.deepEqual(b.position, a.position);
  await page.evaluate(() => window.mover.drive.reset());
  await waitStep(() => window.mover.store.state.step === 0 && window.mover.store.state.end === 0);
  const c = await state();
  assert.deepEqual(c.position, [0, 0, 0]);
  assert.deepEqual(c.velocity, [150, 0, 0]);
});

test('a plot shows a series of the right length', async () => {
  await page.evaluate(() => window.mover.drive.step(100));
  await waitStep(() => window.mover.store.state.step === 100);
  await page.evaluate(() => window.mover.addPlot('position x'));
  await page.evaluate(() => window.mover.addPlot('force left_engine'));
  await page.waitForFunction(() => window.mover.plotLengths().every((p) => p.length === 101), null, { timeout: 20000 });
  const plots = await page.evaluate(() => window.mover.plotLengths());
  assert.deepEqual(plots, [{ series: 'position x', length: 101 }, { series: 'force left_engine', length: 101 }]);
  // 100 more steps: the series grows to 201.
  await page.evaluate(() => window.mover.drive.step(100));
  await page.waitForFunction(() => window.mover.plotLengths().every((p) => p.length === 201), null, { timeout: 20000 });
  await shot('drive-plot.png');
  // The plot draws: its line's colour on the canvas.
  const n = await page.evaluate(() => {
    const c = document.querySelector('#plots canvas');
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let k = 0;
    for (let i = 0; i < px.length; i += 4) if (px[i] === 255 && Math.abs(px[i + 1] - 140) < 8 && px[i + 2] < 60) k++;
    return k;
  });
  assert.ok(n > 50, `${n} pixels of the plotted line`);
});

// The share of the view's pixels that are not the background.
async function drawn() {
  const all = await page.evaluate(() => {
    const c = document.querySelector('#view canvas');
    const gl = c.getContext('webgl2');
    const px = new Uint8Array(c.width * c.height * 4);
    gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return Array.from(px);
  });
  let n = 0;
  for (let i = 0; i < all.length; i += 4) if (Math.abs(all[i] - 0x1b) + Math.abs(all[i + 1] - 0x1f) + Math.abs(all[i + 2] - 0x27) > 12) n++;
  return n / (all.length / 4);
}

test('the chase and cockpit cameras render the jet in flight', async () => {
  await page.evaluate(() => window.mover.drive.play());
  await waitStep(() => window.mover.store.state.step > 260);
  await page.evaluate(() => window.mover.driveView({ camera: 'chase', hud: false }));
  await page.waitForTimeout(300);
  await shot('drive-chase.png');
  const chase = await drawn();
  assert.ok(chase > 0.02 && chase < 0.9, `chase camera: ${(chase * 100).toFixed(1)}% of the view drawn`);
  // behind and above: the jet is in the middle of the view
  const mid = await page.evaluate(() => { const c = document.querySelector('#view canvas'); return [c.width / 2, c.height / 2]; });
  const around = [];
  for (let dy = -40; dy <= 40; dy += 8) for (let dx = -40; dx <= 40; dx += 8) around.push([mid[0] + dx, mid[1] + dy]);
  const px = await pixels(page, around);
  assert.ok(px.some((p) => Math.abs(p[0] - BACKGROUND[0]) + Math.abs(p[1] - BACKGROUND[1]) + Math.abs(p[2] - BACKGROUND[2]) > 30),
    'the jet near the middle of the chase view');
  await page.evaluate(() => window.mover.driveView({ camera: 'cockpit' }));
  await page.waitForTimeout(300);
  await shot('drive-cockpit.png');
  const cockpit = await drawn();
  assert.ok(cockpit > 0.01, `cockpit camera: ${(cockpit * 100).toFixed(1)}% of the view drawn`);
  await page.evaluate(() => window.mover.driveView({ camera: 'orbit', hud: true }));
  await page.evaluate(() => window.mover.drive.pause());
});

// Pixels in the shards' colour (colors.js C.shard, 0xd08040) as the lamp lights it: red 1.6
// times green, green twice blue.
const shardPixels = () => page.evaluate(() => {
  const c = document.querySelector('#view canvas');
  const gl = c.getContext('webgl2');
  const px = new Uint8Array(c.width * c.height * 4);
  gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let k = 0;
  for (let i = 0; i < px.length; i += 4) {
    const [r, g, b] = [px[i], px[i + 1], px[i + 2]];
    if (r > 30 && b > 6 && Math.abs(r / g - 1.625) < 0.15 && Math.abs(g / b - 2) < 0.35) k++;
  }
  return k;
});

test('an explosion on the breakable cube breaks a polygon and draws its shards', async () => {
  await page.selectOption('#doc-select', '1');
  await page.waitForFunction(() => window.mover.store.current === 1 && window.mover.store.geometry[1]);
  await page.evaluate(() => window.mover.drive.setup({ doc: 1 }));
  await waitStep(() => window.mover.store.drive.doc === 1 && window.mover.store.state.step === 0);
  await page.evaluate(() => window.mover.setView({ preset: 'three-quarter' }));
  await page.evaluate(() => window.mover.driveView({ tool: 'explode', explosion: 10 }));
  const before = await shardPixels();
  // Click just off the cube's +X face (the one that breaks): the point under the mouse.
  const target = await page.evaluate(() => {
    const r = document.querySelector('#view canvas').getBoundingClientRect();
    for (let y = r.top + 10; y < r.bottom; y += 6) for (let x = r.left + 10; x < r.right; x += 6) {
      const p = window.mover.pick(x, y);
      if (p && p.polygon === 5) return { x, y };
    }
    return null;
  });
  assert.ok(target, 'the +X face is in view');
  await page.mouse.click(target.x, target.y);
  await page.waitForFunction(() => window.mover.store.lastExplosion, null, { timeout: 20000 });
  const report = await page.evaluate(() => window.mover.store.lastExplosion);
  assert.equal(report.broke, 1);
  assert.ok(report.shards_made > 0);
  await page.evaluate(() => window.mover.drive.step(3));
  await waitStep(() => window.mover.store.state.step === 3 && window.mover.store.state.shards.length > 0);
  await page.waitForFunction(() => window.mover.shardsDrawn() > 0);
  const shards = await page.evaluate(() => window.mover.shardsDrawn());
  assert.equal(shards, report.shards_made);
  await page.waitForTimeout(200);
  await shot('drive-explosion.png');
  const n = await shardPixels();
  assert.ok(n > before + 100, `${n} pixels of the shards' colour after the explosion, ${before} before`);
  await page.evaluate(() => window.mover.driveView({ tool: 'none' }));
});

test('no console errors', () => {
  assert.deepEqual(errors, []);
});
