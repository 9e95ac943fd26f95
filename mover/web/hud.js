// hud.js - the drive's head-up display, from each state frame: speed, altitude, heading,
// attitude, angular rates and g-load of the driven object; each force's magnitude as a bar
// (red when it is at one end of its constraints); each control's pose (marked when the
// server clamped what was asked into its range).
import { S } from './strings.js';
import { store, subscribe, atViewFrame } from './store.js';
import { driving } from './drive_view.js';

const DEG = 180 / Math.PI, G0 = 9.80665;

function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
}

// No "-0.0": a value that rounds to zero is shown as 0.
const fmt = (v, d = 1) => (Number.isFinite(v) ? (Math.abs(v) < 0.5 * 10 ** -d ? 0 : v).toFixed(d) : '—');

export function hud(container) {
  const box = el('div', 'hud');
  box.id = 'hud';
  box.hidden = true;
  container.appendChild(box);
  const top = el('div', 'hud-numbers');
  const forces = el('div', 'hud-bars');
  const controls = el('div', 'hud-bars');
  box.append(top, forces, controls);
  let layout = '';
  const rows = { forces: [], controls: [] };

  // A bar: its label, a track with a fill, and a value.  The page writes only what changed:
  // the value's text node's data, the fill's width and the row's marks, each when it differs
  // from what is shown (an unchanged write still costs the browser a style and layout pass).
  const bar = (parent, label) => {
    const row = el('div', 'hud-row');
    const name = el('span', 'hud-name', label), track = el('span', 'hud-track'), fill = el('span', 'hud-fill');
    const value = el('span', 'hud-value');
    const text = document.createTextNode('');
    value.appendChild(text);
    track.appendChild(fill);
    row.append(name, track, value);
    parent.appendChild(row);
    return { row, fill, value, text, width: '', hidden: false, marks: '' };
  };
  const setText = (node, s) => { if (node.data !== s) node.data = s; };
  const setWidth = (b, w) => { if (b.width !== w) { b.width = w; b.fill.style.width = w; } };
  const setHidden = (b, h) => { if (b.hidden !== h) { b.hidden = h; b.row.hidden = h; } };
  const setMarks = (b, limit, asleep) => {
    const k = `${+limit}${+asleep}`;
    if (b.marks === k) return;
    b.marks = k;
    b.row.classList.toggle('limit', limit);
    b.row.classList.toggle('asleep', asleep);
  };
  const topText = document.createTextNode('');
  top.appendChild(topText);

  let shown = 0, scheduled = false;
  subscribe((what) => {
    if (what !== 'state' && what !== 'drive' && what !== 'view') return;
    // While the drive plays, 20 times a second at most: the frames come 60 a second, and each
    // change of the page's text costs the browser a style, layout and paint before it can draw
    // the next frame (docs/mover.md, "Input latency").  And then at the next animation frame,
    // with the latest state: the text changes in the task whose frame lays it out, so a key
    // pressed between frames does not find it changed and wait for a layout first (the view's
    // next frame: store.js, atViewFrame).  Paused,
    // stepped or sought: at once.
    if (what === 'state' && store.state?.playing) {
      if (scheduled || performance.now() - shown < 50) return;
      scheduled = true;
      atViewFrame(() => { scheduled = false; draw(); });
      return;
    }
    draw();
  });

  function draw() {
    const f = store.state, d = store.drive;
    shown = performance.now();
    const hide = !store.driveView.hud || !f || !d?.objects?.length || d.doc !== store.current;
    if (box.hidden !== hide) box.hidden = hide;
    if (hide) return;
    const det = f.detail.find((x) => x.index === 0);
    const o = d.objects[0];
    if (!det || !o) return;
    const key = `${d.revision}:${o.forces.map((x) => x.name).join(',')}:${o.controls.map((x) => x.name).join(',')}`;
    if (key !== layout) {
      layout = key;
      forces.replaceChildren();
      controls.replaceChildren();
      rows.forces = o.forces.map((x) => bar(forces, x.name || '(unnamed)'));
      rows.controls = o.controls.map((c) => ({ name: c.name, def: c, axes: ['x', 'y', 'z', 'roll', 'yaw', 'pitch'].map((a) => bar(controls, `${c.name} ${a}`)) }));
    }
    const v = det.velocity, speed = Math.hypot(v[0], v[1], v[2]);
    const k = 0, pos = [f.poses[7 * k], f.poses[7 * k + 1], f.poses[7 * k + 2]];
    const [roll, yaw, pitch] = det.euler.map((x) => x * DEG);
    // Heading: the compass bearing of the nose, yaw turning it left (positive yaw) from +X.
    const heading = ((-yaw % 360) + 360) % 360;
    const gload = det.specific[1] / G0;
    setText(topText, [
      `${S.hud.speed} ${fmt(speed)} m/s`, `${S.hud.altitude} ${fmt(pos[1])} m`, `${S.hud.heading} ${fmt(heading)}°`,
      `${S.hud.attitude} ${fmt(roll)}° / ${fmt(pitch)}°`,
      `${S.hud.rates} ${det.angular.map((x) => fmt(x * DEG)).join(' ')} °/s`, `${S.hud.gload} ${fmt(gload, 2)} g`,
      det.frozen ? S.hud.frozen : '', det.asleep ? S.hud.kinematic : '', f.behind ? 'behind real time' : '',
    ].filter(Boolean).join('\n'));
    det.forces.forEach((x, i) => {
      const r = rows.forces[i];
      if (!r) return;
      const range = o.forces[i]?.magnitude_range || [null, null];
      const top = Math.max(Math.abs(range[0] ?? 0), Math.abs(range[1] ?? 0), Math.abs(x.magnitude), 1);
      setWidth(r, `${Math.min(100, (100 * x.magnitude) / top)}%`);
      setText(r.text, `${fmt(x.magnitude / 1000, 1)} kN${x.atLimit ? ` (${S.hud.atLimit})` : ''}`);
      setMarks(r, x.atLimit, x.asleep);
    });
    det.controls.forEach((x, i) => {
      const r = rows.controls[i];
      if (!r) return;
      const pose = [...x.translation, ...x.rotation];
      const lo = [...r.def.translation_lower, ...r.def.rotation_lower], hi = [...r.def.translation_upper, ...r.def.rotation_upper];
      r.axes.forEach((b, a) => {
        const span = (hi[a] ?? 0) - (lo[a] ?? 0);
        setHidden(b, !(span > 0 && Number.isFinite(span)));
        if (b.hidden) return;
        setWidth(b, `${(100 * (pose[a] - lo[a])) / span}%`);
        setText(b.text, `${fmt(a >= 3 ? pose[a] * DEG : pose[a], a >= 3 ? 1 : 3)}${a >= 3 ? '°' : ' m'}${x.clamped ? ` (${S.hud.clamped})` : ''}`);
        setMarks(b, x.clamped, false);
      });
    });
    box.classList.toggle('live', driving());
  }
}
