// dis.test.mjs - the test drive in a DIS exercise, in a real browser: `offc mover --dis` on a
// loopback port hears `offc sim --dis` publishing a cube there, and the page draws the cube's
// ghost (a box of the stand-in size of its entity type, labelled with its marking, at the pose
// the state frames carry) and takes it away when it times out.  A screenshot goes to $OUT.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, copyFileSync, rmSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { startMover, stopMover, launch, openPage, pixels, nextFrame } from './lib.mjs';

const OFFC = process.env.OFFC || 'build/offc';
const OUT = process.env.OUT || 'build/browser';
const BACKGROUND = [0x1b, 0x1f, 0x27];
// A port of this run's own on the host's loopback (the suite has no network namespace).
const PORT = 21000 + (process.pid % 20000);

let dir, jet, cube, mover, browser, page, sim;
const errors = [];

before(async () => {
  mkdirSync(OUT, { recursive: true });
  dir = mkdtempSync(path.join(tmpdir(), 'offc-dis-'));
  jet = path.join(dir, 'jet.off');
  copyFileSync('examples/jet.off', jet);
  // The cube, 9 m above the jet's start: its ghost is drawn over the jet, in the view.
  cube = path.join(dir, 'cube.off');
  writeFileSync(cube, readFileSync('examples/cube.off', 'utf8').replace('defphysics\n', 'defphysics\n    location 0 9 0\n'));
  mover = await startMover(OFFC, [jet], ['--dis', `127.0.0.1:${PORT}`, '--dis-heartbeat', '0.5']);
  browser = await launch(1280, 800);
  page = await openPage(browser.context, mover.url, errors);
  await page.waitForFunction(() => window.mover.store.state && window.mover.store.drive?.objects?.length, null, { timeout: 60000 });
});

after(async () => {
  if (sim && sim.exitCode === null) sim.kill('SIGTERM');
  if (browser) await browser.close();
  const code = mover ? await stopMover(mover) : 0;
  rmSync(dir, { recursive: true, force: true });
  assert.equal(code, 0, 'offc mover stops cleanly on SIGTERM');
  assert.match(mover.stderr(), /offc: dis: the driven object goes to 127\.0\.0\.1:\d+ \(unicast\)/);
  assert.match(mover.stderr(), /offc: dis: entity 1:1:1 'jet', type 1:2:225:1:0:0:0 \(the driven object\)/);
  assert.match(mover.stderr(), /offc: dis: sent \d+ Entity State PDUs .* heard 1 entities/);
});

test('a remote entity heard over DIS is drawn as a ghost, labelled with its marking, and goes when it times out', async () => {
  // Another simulator in the exercise: offc sim publishing the cube (site 2), in real time,
  // until the test has seen what it wants of the ghost and stops it.  (It ran for a fixed 6 s:
  // on a loaded machine the sim's start and the page's checks below took longer than that, the
  // cube stopped being published mid-way and its ghost timed out before the pixel was read.)
  sim = spawn(OFFC, ['sim', cube, '--duration', '600', '--every', '1', '--dis', `127.0.0.1:${PORT}`, '--dis-site', '2',
    '--realtime', '--dis-heartbeat', '0.5'], { stdio: ['ignore', 'ignore', 'pipe'] });
  let simErr = '';
  sim.stderr.on('data', (d) => { simErr += d; });
  await page.waitForFunction(() => window.mover.ghostsDrawn().some((g) => g.marking === 'cube'), null, { timeout: 30000 });
  const [g] = await page.evaluate(() => window.mover.ghostsDrawn());
  assert.equal(g.id, '2:1:1');
  assert.equal(g.label, 'cube');
  assert.ok(g.visible);
  // Kind 0 ("other"): the stand-in box of anything else, 5 m a side (docs/dis.md, "Ghosts").
  assert.deepEqual(g.size, [5, 5, 5]);
  // Where offc sim has it: its location (the cube has no gravity), through both programs' frames.
  for (const [k, want] of [0, 9, 0].entries()) assert.ok(Math.abs(g.position[k] - want) < 1e-6, `position ${g.position}`);
  // The state frame carried it (the page's decoder read the ghost section).
  const fg = await page.evaluate(() => window.mover.store.state.ghosts);
  assert.equal(fg.length, 1);
  assert.equal(fg[0].marking, 'cube');
  assert.deepEqual(fg[0].type, [0, 0, 0, 0, 0, 0, 0]);
  // It covers pixels of its own: its centre is not the background, once the view has drawn a
  // frame with it.  The box joins the scene when the state frame comes; the view draws it at
  // its next animation frame, which a loaded machine's renderer may take much longer than any
  // fixed wait to reach (a wait of 300 ms here read the background under load), so the test
  // waits for a frame drawn after the ghost was in the scene.
  await nextFrame(page);
  const at = await page.evaluate(() => window.mover.toScreen([0, 9, 0]));
  const canvas = await page.evaluate(() => { const r = document.querySelector('#view canvas').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; });
  await page.screenshot({ path: path.join(OUT, 'dis-ghost.png') });
  assert.ok(at[0] > canvas[0] && at[0] < canvas[0] + canvas[2] && at[1] > canvas[1] && at[1] < canvas[1] + canvas[3],
    `the ghost's centre ${at} is in the view ${canvas}`);
  const dpr = await page.evaluate(() => window.devicePixelRatio);
  const [px] = await pixels(page, [[Math.round((at[0] - canvas[0]) * dpr), Math.round((at[1] - canvas[1]) * dpr)]]);
  assert.notDeepEqual(px.slice(0, 3), BACKGROUND, 'the ghost is drawn where it is');
  // offc sim's entities are friendly (force 1): the box is blue at 45 % over the background
  assert.equal(fg[0].force, 1);
  assert.ok(px[2] > BACKGROUND[2] + 25 && px[2] > px[0] + 25, `pixel ${px}`);
  // The sender was publishing all along (it has not stopped of itself, nor failed to send)...
  assert.equal(sim.exitCode, null, simErr);
  assert.match(simErr, /offc: dis: publishing 1 object to 127\.0\.0\.1:\d+ \(unicast, sending only\) as site 2 /);
  assert.doesNotMatch(simErr, /cannot send|rejected/);
  // ... and stops: 2.4 heartbeats later (the mover's --dis-heartbeat 0.5 s) the ghost goes.
  // SIGTERM stops offc sim at its next step, cleanly: exit status 143 (128 + 15) and a line
  // naming the step (docs/offc.1, sim), its real-time wait for the step cut short.
  const stopped = new Promise((resolve) => sim.on('close', resolve)); // exited, and stderr read to its end
  sim.kill('SIGTERM');
  await stopped;
  assert.equal(sim.exitCode, 143, simErr);
  assert.match(simErr, /\noffc: stopped by SIGTERM after step \d+ of 60000, at t=[0-9.]+ s: the output ends with its sample\n/);
  await page.waitForFunction(() => window.mover.ghostsDrawn().length === 0, null, { timeout: 30000 });
  assert.deepEqual(errors, []);
});
