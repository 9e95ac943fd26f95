// mover_bench.mjs - `make bench` for the Mover Tool: the time from starting `offc mover` to
// the first rendered frame in headless chromium (already running: its own start is not the
// tool's), for the jet and the generated million-polygon object; then the server's figures
// (bytes per polygon, recompile latency) from moverbench.  Figures on a shared machine are
// noisy: they are printed as measured, with the aims beside them.
import { execFileSync } from 'node:child_process';
import { existsSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { startMover, stopMover, launch, openPage } from '../tests/browser/lib.mjs';

const OFFC = process.env.OFFC || 'build/offc';
const OUT = process.env.OUT || 'build/bench';
const GENOBJ = process.env.GENOBJ || path.join(OUT, 'genobj');
const MOVERBENCH = process.env.MOVERBENCH || path.join(OUT, 'moverbench');

function generate(n, file) {
  if (!existsSync(file)) writeFileSync(file, execFileSync(GENOBJ, [String(n)], { maxBuffer: 1 << 30 }));
  return file;
}

async function firstFrame(browser, file, runs) {
  const times = [];
  for (let i = 0; i < runs; i++) {
    const errors = [];
    // The tab is open before offc starts: the browser's own start is not the tool's.
    const page = await browser.context.newPage();
    page.on('pageerror', (e) => errors.push(e.message));
    const m = await startMover(OFFC, [file]);
    const printed = Date.now() - m.startedAt;
    await page.goto(m.url);
    await page.waitForFunction(() => window.mover && window.mover.firstFrame > 0, null, { timeout: 600000 });
    const t = await page.evaluate(() => ({ first: window.mover.firstFrame, origin: performance.timeOrigin,
      marks: Object.fromEntries(performance.getEntriesByType('mark').map((k) => [k.name, k.startTime])) }));
    times.push({ total: t.first - m.startedAt, printed, url: t.origin - m.startedAt, marks: t.marks });
    await page.close();
    await stopMover(m);
    if (errors.length) throw new Error(errors.join('\n'));
  }
  times.sort((a, b) => a.total - b.total);
  return times[Math.floor(times.length / 2)];
}

const jet = 'examples/jet.off';
const big = generate(1000000, path.join(OUT, 'large.off'));
const mid = generate(100000, path.join(OUT, 'mover-100k.off'));
const browser = await launch(1280, 800);
try {
  console.log('Mover Tool benchmark (measured under load on a shared 2-core machine)');
  const j = await firstFrame(browser, jet, 5);
  const detail = (x) => `[URL printed ${(x.printed / 1000).toFixed(2)} s, page requested ${(x.url / 1000).toFixed(2)} s; ` +
    `then scripts run ${((x.marks['mover:main'] || 0) / 1000).toFixed(2)} s, geometry in ${((x.marks['mover:geometry'] || 0) / 1000).toFixed(2)} s]`;
  console.log(`  first frame, jet:              ${(j.total / 1000).toFixed(2)} s after offc mover starts (median of 5; aim < 0.5 s)  ${detail(j)}`);
  const b = await firstFrame(browser, big, 1);
  console.log(`  first frame, 1M polygons:      ${(b.total / 1000).toFixed(2)} s after offc mover starts (aim < 3 s)  ${detail(b)}`);
} finally {
  await browser.close();
}
for (const f of [jet, mid, big]) process.stdout.write(execFileSync(MOVERBENCH, [f, f === big ? '5' : '20'], { encoding: 'utf8' }));
