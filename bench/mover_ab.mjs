// mover_ab.mjs - A/B of the jet's first frame: one chromium, offc binaries taking turns
// (A B, B A, A B, ...), each step's mark from offc's start, and the CPU time (user + sys) the
// browser's GPU and renderer processes' threads spent on each open, read from /proc (less load-dependent
// where wall time is not; docs/mover.md, "How fast it opens", ninth session).
//   usage: [FILE=examples/jet.off] [VERBOSE=1] node bench/mover_ab.mjs RUNS OFFC_A [OFFC_B...]
import { mkdtempSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import { loadavg, tmpdir } from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { startMover, stopMover, CHROMIUM, CHROMIUM_ARGS } from '../tests/browser/lib.mjs';

const [runs, ...offcs] = process.argv.slice(2);
const file = process.env.FILE || 'examples/jet.off';
if (!(Number(runs) > 0) || offcs.length === 0) {
  console.error('usage: [FILE=examples/jet.off] [VERBOSE=1] node bench/mover_ab.mjs RUNS OFFC_A [OFFC_B...]');
  process.exit(2);
}

// The CPU seconds of chromium's processes of this browser, by type (gpu-process, renderer).
function cpuByType(profile) {
  const out = {};
  for (const d of readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    let cmd;
    try { cmd = readFileSync(`/proc/${d}/cmdline`, 'utf8'); } catch { continue; }
    if (!cmd.includes('chromium') || !cmd.includes(profile)) continue;
    const type = (cmd.match(/--type=([a-z-]+)/) || [0, 'browser'])[1];
    // The time on a processor of each of its threads, in ns (schedstat): exact, where the
    // process's utime and stime are in clock ticks of 10 ms, as long as an open.
    let ns = 0;
    try {
      for (const t of readdirSync(`/proc/${d}/task`)) ns += Number(readFileSync(`/proc/${d}/task/${t}/schedstat`, 'utf8').split(' ')[0]);
    } catch { continue; }
    out[type] = (out[type] || 0) + ns / 1e9;
  }
  return out;
}

// As lib.mjs's launch(), keeping the profile's path to find the browser's processes by.
const profile = mkdtempSync(path.join(tmpdir(), 'offc-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS, viewport: { width: 1280, height: 800 },
});
const browser = { context, close: async () => { await context.close(); rmSync(profile, { recursive: true, force: true }); } };
const results = offcs.map(() => []);
const failed = offcs.map(() => 0); // opens with no first frame in TIMEOUT_MS (left out of the medians)
const loads = [loadavg()[0]];
try {
  for (let i = 0; i < Number(runs); i++) {
    // The first of a turn alternates (A B, B A, ...): the one that goes first comes out slower.
    const order = offcs.map((_, k) => k);
    if (i % 2 !== 0) order.reverse();
    for (const b of order) {
      const errors = [];
      const page = await browser.context.newPage();
      page.on('pageerror', (e) => errors.push(e.message));
      page.on('crash', () => console.error(`run ${i} of ${offcs[b]}: the page crashed`));
      page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
      await page.addInitScript(() => {
        const mark = performance.mark.bind(performance);
        performance.mark = (name, ...more) => {
          const r = mark(name, ...more);
          if (name === 'mover:first-frame') {
            const gl = document.querySelector('#view canvas')?.getContext('webgl2');
            if (gl) gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
            mark('mover:pixels');
          }
          return r;
        };
      });
      await new Promise((r) => setTimeout(r, 300)); // the tab settled: its own start is not the tool's
      const cpu0 = profile ? cpuByType(profile) : {};
      const m = await startMover(offcs[b], [file]);
      const printed = Date.now() - m.startedAt;
      await page.goto(m.url);
      try {
        await page.waitForFunction(() => window.mover && window.mover.firstFrame > 0, null, { timeout: Number(process.env.TIMEOUT_MS || 600000) });
      } catch (e) {
        const at = await page.evaluate(() => ({ url: location.href.replace(/token=[^&]*/, 'token=...'), marks: performance.getEntriesByType('mark').map((k) => k.name).join(' '),
          hidden: document.hidden, html: document.documentElement.outerHTML.slice(0, 120) })).catch(() => ({}));
        console.error(`run ${i} of ${offcs[b]}: no first frame (${e.message.split('\n')[0]}); reached ${JSON.stringify(at)}; offc's stderr: ${m.stderr()}`);
        failed[b]++;
        results[b].push(null);
        await page.close();
        await stopMover(m);
        continue;
      }
      const t = await page.evaluate(() => ({ origin: performance.timeOrigin,
        marks: Object.fromEntries(performance.getEntriesByType('mark').map((k) => [k.name, k.startTime])),
        load: performance.getEntriesByType('navigation')[0]?.loadEventStart || undefined }));
      const cpu1 = profile ? cpuByType(profile) : {};
      const r = { printed, url: t.origin - m.startedAt };
      for (const [k, v] of Object.entries(t.marks)) r[k.replace('mover:', '')] = t.origin + v - m.startedAt;
      if (t.load) r.load = t.origin + t.load - m.startedAt;
      r.gpuCpu = 1000 * ((cpu1['gpu-process'] || 0) - (cpu0['gpu-process'] || 0));
      r.rendCpu = 1000 * ((cpu1.renderer || 0) - (cpu0.renderer || 0));
      results[b].push(r);
      if (process.env.VERBOSE) console.error(`run ${i} ${offcs[b]}: pixels ${r.pixels.toFixed(0)}`);
      await page.close();
      await stopMover(m);
      // A closed page's renderer tears its compositor down about a second later (a delayed
      // task): not in the next run.
      await new Promise((r) => setTimeout(r, 1500));
      if (errors.length) throw new Error(errors.join('\n'));
    }
  }
} finally {
  loads.push(loadavg()[0]);
  await browser.close();
}
const med = (xs) => { const s = xs.filter((x) => x !== undefined && !Number.isNaN(x)).sort((a, b) => a - b); return s.length ? s[Math.floor(s.length / 2)] : NaN; };
const keys = ['printed', 'url', 'context', 'ws-open', 'bundle', 'main', 'renderer', 'warm', 'views', 'welcome', 'geometry',
  'decoded', 'object-built', 'first-render', 'first-frame', 'pixels', 'load', 'gpuCpu', 'rendCpu'];
console.log(`${file}, ${runs} runs each, taking turns; load average ${loads.map((x) => x.toFixed(1)).join(' -> ')}; medians in ms`);
console.log(['step', ...offcs.map((o, b) => `${String.fromCharCode(65 + b)}`)].join('\t'));
const ok = results.map((rs) => rs.filter(Boolean));
for (const k of keys) console.log([k.padEnd(12), ...ok.map((rs) => med(rs.map((r) => r[k])).toFixed(0))].join('\t'));
// The paired difference of the pixels (B - A, run by run) and how often B was sooner.
if (offcs.length === 2) {
  const both = results[0].map((a, i) => [a, results[1][i]]).filter(([a, b]) => a && b);
  const d = both.map(([a, b]) => b.pixels - a.pixels);
  const dg = both.map(([a, b]) => b.gpuCpu - a.gpuCpu);
  console.log(`pixels B-A paired median ${med(d).toFixed(0)} ms, B sooner in ${d.filter((x) => x < 0).length} of ${d.length}; GPU-process CPU B-A median ${med(dg).toFixed(0)} ms`);
}
console.log('opens with no first frame (left out):', failed.join(' | '));
console.log('runs with a frame drawn before the object:', ok.map((rs) => rs.filter((r) => r['first-render'] < r['object-built']).length).join(' | '));
console.log('raw pixels:', results.map((rs) => rs.map((r) => (r ? r.pixels.toFixed(0) : '-')).join(' ')).join(' | '));
