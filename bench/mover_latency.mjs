// mover_latency.mjs - `make bench`: the Mover Tool's input latency, from a key press in the page
// to the first streamed state that reflects it, measured in headless chromium over loopback: the
// page notes the key's event time and, when a state frame arrives carrying the id of the
// set_control request that key sent, the time its handler ran (controls_input.js,
// store.latency).  The drive plays at 1x meanwhile, streaming 60 frames a second, and the page
// draws each.  Headless chromium draws with SwiftShader, on the CPU, so the time a frame takes
// to draw is in the figure (a message waits for the drawing under way): it is measured at the
// tests' window size and at a small one.  Median and 99th percentile of the presses; aim: p99 <
// 50 ms.  bench/mover_drive_bench.py measures the server's part alone.  The machine is shared:
// figures are measured under load.
import { startMover, stopMover, launch, openPage } from '../tests/browser/lib.mjs';

const OFFC = process.env.OFFC || 'build/offc';
const N = Number(process.env.PRESSES || 200);

async function measure(width, height) {
  const m = await startMover(OFFC, ['examples/jet.off']);
  const browser = await launch(width, height);
  try {
    const errors = [];
    const page = await openPage(browser.context, m.url, errors);
    await page.waitForFunction(() => window.mover.store.state && window.mover.store.drive?.objects?.length);
    await page.evaluate(() => window.mover.drive.play());
    await page.evaluate(() => {
      window.mover.store.latency.length = 0;
      // The main thread's long tasks (over 50 ms: mostly SwiftShader drawing a frame), which a
      // key press or a frame waits behind.
      window.__long = [];
      new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__long.push(e.duration); }).observe({ type: 'longtask' });
    });
    for (let i = 0; i < N; i++) {
      // Alternately throttle up and down: every press changes the pose asked for.
      const key = i % 2 ? 'KeyS' : 'KeyW';
      await page.keyboard.down(key);
      await page.waitForTimeout(30);
      await page.keyboard.up(key);
      await page.waitForTimeout(40 + (i % 7) * 5);
    }
    await page.waitForTimeout(500);
    const lat = (await page.evaluate(() => window.mover.store.latency.slice())).sort((a, b) => a - b);
    const long = (await page.evaluate(() => window.__long.slice())).sort((a, b) => a - b);
    if (errors.length) throw new Error(errors.join('\n'));
    const q = (p) => lat[Math.min(lat.length - 1, Math.floor(p * lat.length))];
    console.log(`  ${width}x${height} view: key press to the first streamed state that shows it: median ${q(0.5).toFixed(1)} ms, ` +
      `p99 ${q(0.99).toFixed(1)} ms over ${lat.length} inputs (aim p99 < 50 ms): ${lat.length >= N / 2 && q(0.99) < 50 ? 'PASS' : 'MISS'}`);
    console.log(`    the page's main thread meanwhile: ${long.length} tasks over 50 ms, the longest ${(long[long.length - 1] || 0).toFixed(0)} ms`);
  } finally {
    await browser.close();
    await stopMover(m);
  }
}

console.log('Mover Tool input latency in the browser (headless chromium, SwiftShader; measured under load on a shared 2-core machine)');
await measure(1280, 800);
await measure(640, 360);
