// panel_drive.js - the test drive's panel: play, pause, step, reset and the speed; the camera,
// the mouse's tool and the explosion's magnitude; the kinematic mode; "set initial state from
// now"; the setup (dt, integrator, gravity); the controls' sliders and key bindings; the
// testbed; the plots; the exports.
import { S } from './strings.js';
import { store, update, subscribe, atViewFrame } from './store.js';
import { drive } from './actions.js';
import { input, AXES, AXIS_NAMES, setAxis, rebind, resetBindings } from './controls_input.js';
import { seriesOf } from './plots.js';

const DEG = 180 / Math.PI;
// While the drive plays, the panel's text changes at most this often (ms).
const PLAYING_MS = 250;

function download(name, text) {
  const url = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

const clear = (f) => { for (const c of [...f.controllers]) c.destroy(); for (const x of [...f.folders]) x.destroy(); };

export function drivePanel(gui, view, plots) {
  const folder = gui.addFolder(S.drive.panel);
  folder.domElement.id = 'drive-panel';
  const info = { status: '' };
  const statusC = folder.add(info, 'status').name('').disable();
  const buttons = {
    play: () => (store.state?.playing ? drive.pause() : drive.play(store.drive?.speed)).catch(() => {}),
    step: () => drive.step(1).catch(() => {}),
    step10: () => drive.step(10).catch(() => {}),
    reset: () => drive.reset().catch(() => {}),
    initial: () => drive.setInitial(0).catch(() => {}),
  };
  const playC = folder.add(buttons, 'play').name(S.drive.play);
  folder.add(buttons, 'step').name(S.drive.step);
  folder.add(buttons, 'step10').name(S.drive.step10);
  folder.add(buttons, 'reset').name(S.drive.reset);
  const speed = { speed: 1 };
  folder.add(speed, 'speed', 0.1, 10, 0.1).name(S.drive.speed).onFinishChange((v) => drive.speed(v).catch(() => {}));
  const dv = store.driveView;
  const cameraC = folder.add(dv, 'camera', Object.fromEntries(Object.entries(S.drive.cameras).map(([k, v]) => [v, k])))
    .name(S.drive.camera).onChange(() => { view.controls.enabled = dv.camera === 'orbit'; update('view'); });
  const toolC = folder.add(dv, 'tool', Object.fromEntries(Object.entries(S.drive.tools).map(([k, v]) => [v, k])))
    .name(S.drive.tool).onChange(() => { view.controls.enabled = dv.tool === 'none' && dv.camera === 'orbit'; });
  folder.add(dv, 'explosion', 0, 1e8).name(S.drive.explosion);
  const hudC = folder.add(dv, 'hud').name(S.drive.hud).onChange(() => update('view'));
  // The lowest layer: the velocities set directly, forces off.
  const kin = { on: false, linear: '150 0 0', angular: '0 0 0' };
  folder.add(kin, 'on').name(S.drive.kinematic).onChange((v) => drive.kinematic(0, v).catch(() => {}));
  folder.add(kin, 'linear').name(S.drive.linear);
  folder.add(kin, 'angular').name(S.drive.angular);
  folder.add({ set: () => {
    const nums = (t, k) => t.trim().split(/[\s,]+/).map(Number).map((x) => x / k);
    const linear = nums(kin.linear, 1), angular = nums(kin.angular, DEG);
    if (linear.length !== 3 || angular.length !== 3 || [...linear, ...angular].some((x) => !Number.isFinite(x))) {
      update('status', { status: S.errors.prefix + 'three numbers each', statusError: true });
      return;
    }
    drive.state(0, { linear, angular }).catch(() => {});
  } }, 'set').name(S.drive.setVelocity);
  folder.add(buttons, 'initial').name(S.drive.initial);

  // ---- setup ----
  const setupF = folder.addFolder(S.drive.setup);
  setupF.close();
  const setup = { dt: 0.01, integrator: 'rk4', gravity: 'files', record: true };
  setupF.add(setup, 'dt').name(S.drive.dt);
  setupF.add(setup, 'integrator', ['rk4', 'semi-implicit', 'paper']).name(S.drive.integrator);
  setupF.add(setup, 'gravity').name(S.drive.gravity);
  setupF.add(setup, 'record').name(S.drive.record);
  setupF.add({ apply: () => {
    const g = setup.gravity.trim() === 'files' ? 'files' : Number(setup.gravity);
    drive.setup({ doc: store.current, dt: Number(setup.dt), integrator: setup.integrator, gravity: g, record: setup.record }).catch(() => {});
  } }, 'apply').name(S.drive.apply);

  // ---- controls: sliders and bindings ----
  const inputsF = folder.addFolder(S.drive.inputs);
  const sliders = {};
  const buildInputs = () => {
    clear(inputsF);
    input.controls.forEach((c, ci) => AXES.forEach((axis, k) => {
      const span = c.upper[k] - c.lower[k];
      if (!(span > 0) || !Number.isFinite(span)) return;
      const rot = k >= 3, kk = rot ? DEG : 1;
      const key = `${c.name}.${axis}`;
      sliders[key] = { v: input.desired[ci][k] * kk };
      // A quarter of the range past either end: a slider held there shows the clamping.  The
      // slider snaps to 1/200 of the range from its low end, which rounding keeps a hair off
      // the neutral pose: a value within half a snap of neutral is neutral exactly (the
      // trimmed jet flies level only there).
      const snap = span * kk / 200;
      inputsF.add(sliders[key], 'v', (c.lower[k] - 0.25 * span) * kk, (c.upper[k] + 0.25 * span) * kk, snap)
        .name(`${c.name} ${AXIS_NAMES[axis]} [${rot ? '°' : 'm'}]`)
        .onChange((v) => setAxis(c.name, axis, Math.abs(v - c.neutral[k] * kk) < snap / 2 ? c.neutral[k] : v / kk))
        .domElement.dataset.control = key;
    }));
    for (const b of input.bindings) {
      const o = { plus: () => rebind(b, 'plus'), minus: () => rebind(b, 'minus') };
      const capturing = input.capture?.binding === b ? input.capture.which : null;
      inputsF.add(o, 'plus').name(`${b.c} ${AXIS_NAMES[b.axis]} +: ${capturing === 'plus' ? S.drive.pressKey : b.plus || '—'}`);
      inputsF.add(o, 'minus').name(`${b.c} ${AXIS_NAMES[b.axis]} −: ${capturing === 'minus' ? S.drive.pressKey : b.minus || '—'}`);
    }
    inputsF.add({ reset: () => resetBindings() }, 'reset').name(S.drive.bindingsReset);
    const pad = { p: input.padId ? S.drive.gamepad(input.padId) : S.drive.noGamepad };
    inputsF.add(pad, 'p').name('').disable();
  };

  // ---- testbed ----
  const testbedF = folder.addFolder(S.drive.testbed);
  testbedF.close();
  const tb = { source: '', copies: 1, location: '0 0 30', object: '', at: '0 0 0' };
  let examples = [];
  const buildTestbed = () => {
    clear(testbedF);
    const choices = {};
    store.docs.forEach((d, i) => { if (d) choices[d.path] = `doc:${i}`; });
    for (const e of examples) choices[S.drive.examples + e] = `example:${e}`;
    if (!Object.values(choices).includes(tb.source)) tb.source = Object.values(choices)[0] || '';
    testbedF.add(tb, 'source', choices).name(S.drive.source);
    testbedF.add(tb, 'copies', 1, 1000, 1).name(S.drive.copies);
    testbedF.add(tb, 'location').name(S.drive.location);
    testbedF.add({ add: async () => {
      let doc;
      if (tb.source.startsWith('example:')) doc = (await drive.openExample(tb.source.slice(8))).doc;
      else doc = Number(tb.source.slice(4));
      const location = tb.location.trim().split(/[\s,]+/).map(Number);
      const r = store.docs[doc]?.physics?.sphere_radius || 1;
      await drive.addObject(doc, { copies: tb.copies, location, spacing: [3 * r, 0, 3 * r] });
    } }, 'add').name(S.drive.add);
    testbedF.add({ rm: () => drive.removeAll().catch(() => {}) }, 'rm').name(S.drive.removeAll);
    const labels = (store.drive?.objects || []).slice(1).map((o) => o.label);
    if (labels.length) {
      if (!labels.includes(tb.object)) tb.object = labels[0];
      testbedF.add(tb, 'object', labels).name(S.drive.placeObject);
      testbedF.add(tb, 'at').name(S.drive.location);
      testbedF.add({ place: () => drive.place(tb.object, { location: tb.at.trim().split(/[\s,]+/).map(Number) }).catch(() => {}) }, 'place')
        .name(S.drive.place);
    }
  };

  // ---- plots ----
  const plotsF = folder.addFolder(S.drive.plots);
  const pl = { series: 'position y' };
  const buildPlots = () => {
    clear(plotsF);
    const names = seriesOf(store.drive).map((s) => s.name);
    if (!names.includes(pl.series)) pl.series = names[0] || '';
    plotsF.add(pl, 'series', names).name(S.drive.series);
    plotsF.add({ add: () => plots.add(pl.series) }, 'add').name(S.drive.addPlot);
    plotsF.add({ clear: () => plots.clear() }, 'clear').name(S.drive.clearPlots);
  };

  // ---- exports ----
  const exportF = folder.addFolder(S.drive.exports);
  exportF.close();
  const ex = { every: 10, replay: '' };
  exportF.add(ex, 'every', 1, 1000, 1).name(S.drive.every);
  const doExport = (format, ext) => drive.exportAs(format, ex.every).then((m) => {
    store.lastExport = m;
    ex.replay = m.replay;
    exportF.controllers.forEach((c) => c.updateDisplay());
    download(`drive.${ext}`, m.text);
    update('status', { status: S.drive.exported(`drive.${ext}`), statusError: false });
  }).catch(() => {});
  exportF.add({ csv: () => doExport('csv', 'csv') }, 'csv').name(S.drive.csv);
  exportF.add({ json: () => doExport('json', 'json') }, 'json').name(S.drive.json);
  exportF.add({ script: () => doExport('script', 'offdrive') }, 'script').name(S.drive.script);
  exportF.add(ex, 'replay').name('replay').disable();

  let built = '', shown = 0, scheduled = false;
  const onUpdate = (what) => {
    if (what === 'drive' || what === 'doc' || what === 'bindings') {
      const d = store.drive;
      if (d) {
        setup.dt = d.dt;
        setup.integrator = d.integrator;
        setup.gravity = String(d.gravity);
        setup.record = d.record;
        speed.speed = d.speed;
        setupF.controllers.forEach((c) => c.updateDisplay());
      }
      // The bindings' generation too: the buttons hold the binding objects they rebind.
      const key = `${input.generation}:${d?.revision}:${store.docs.length}:${examples.length}:${JSON.stringify(input.bindings)}:${input.capture ? 1 : 0}:${input.padId}`;
      if (key !== built) {
        built = key;
        buildInputs();
        buildTestbed();
        buildPlots();
      }
    }
    // A quarter of a second apart at most: the panel's text is for a person, the frames come 60
    // a second, and every change of it costs the browser a layout, a paint and a raster of the
    // panel's tiles (docs/mover.md, "Input latency").  While the drive plays, at the next
    // animation frame (as the HUD, hud.js).
    if (what === 'state' && store.state?.playing) {
      if (!scheduled && performance.now() - shown > PLAYING_MS) {
        scheduled = true;
        atViewFrame(() => { scheduled = false; onUpdate('shown-state'); });
      }
    } else if (what === 'shown-state' || ((what === 'state' || what === 'drive') && (what === 'drive' || performance.now() - shown > 100))) {
      shown = performance.now();
      const f = store.state, d = store.drive;
      // Only what changed: lil-gui writes the page's text (a name's, an input's value, a
      // slider's fill) whenever asked, changed or not, and each write costs a layout.
      const status = d?.error ? d.error : f ? S.drive.status(f) + (d?.pending ? ` — ${S.drive.pending(d.pending)}` : '') : '';
      if (status !== info.status) { info.status = status; statusC.updateDisplay(); }
      const label = f?.playing ? S.drive.pause : S.drive.play;
      if (playC._name !== label) playC.name(label);
      // The sliders follow what is asked (keys, gamepad), unless one is being dragged.
      input.controls.forEach((c, ci) => AXES.forEach((axis, k) => {
        const s = sliders[`${c.name}.${axis}`];
        if (!s) return;
        const v = input.desired[ci][k] * (k >= 3 ? DEG : 1);
        if (v !== s.v) { s.v = v; s.stale = true; }
      }));
      inputsF.controllers.forEach((c) => {
        if (!(c.object?.stale) || c.domElement.contains(document.activeElement)) return;
        c.object.stale = false;
        c.updateDisplay();
      });
    }
    // The camera, the tool and the HUD as a script (window.mover.driveView) set them.
    if (what === 'view') for (const c of [cameraC, toolC, hudC]) c.updateDisplay();
    if (what === 'welcome') drive.examples().then((m) => { examples = m.examples; update('bindings'); }).catch(() => {});
  };
  subscribe(onUpdate);
  // Built after the first frame (main.js): what came before is shown now.
  if (store.welcome) onUpdate('welcome');
  onUpdate('drive');
  onUpdate('state');
  return folder;
}
