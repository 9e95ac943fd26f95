// panel_controls.js - the controls and mappings (Layer 3): each control's neutral pose and
// ranges; each mapping's control, force, matrices and key poses; all editable.
import { S, display } from './strings.js';
import { store, update, subscribe, currentDoc } from './store.js';
import { addFieldRows } from './fields_ui.js';
import { setField } from './actions.js';

export function controlsPanel(gui) {
  const controls = gui.addFolder(S.panels.controls);
  const mappings = gui.addFolder(S.panels.mappings);
  let built = null;
  const clear = (f) => { for (const c of [...f.controllers]) c.destroy(); for (const x of [...f.folders]) x.destroy(); };
  const rebuild = () => {
    const d = currentDoc();
    if (!d?.controls) return;
    const key = `${d.doc}:${d.revision}:${store.selection.control}:${store.selection.mapping}`;
    if (key === built) return;
    built = key;
    clear(controls);
    clear(mappings);
    const cnames = d.controls.map((c) => c.name), mnames = d.mappings.map((m) => m.name);
    if (!cnames.includes(store.selection.control)) store.selection.control = cnames[0] ?? null;
    if (!mnames.includes(store.selection.mapping)) store.selection.mapping = mnames[0] ?? null; // nothing adds these here
    const sel = { c: store.selection.control ?? '', m: store.selection.mapping ?? '' };
    if (cnames.length) {
      controls.add(sel, 'c', cnames).name(S.controls.select)
        .onChange((n) => update('selection', { selection: { ...store.selection, control: n } }));
      const c = d.controls.find((x) => x.name === store.selection.control);
      if (c) addFieldRows(controls.addFolder(c.name), 'defcontrol', c);
    }
    if (mnames.length) {
      mappings.add(sel, 'm', mnames).name(S.controls.mapping)
        .onChange((n) => update('selection', { selection: { ...store.selection, mapping: n } }));
      const m = d.mappings.find((x) => x.name === store.selection.mapping);
      if (m) {
        const f = mappings.addFolder(m.name);
        addFieldRows(f, 'defmapping', m, { object: cnames, force: d.forces.map((x) => x.name) });
        if (m.keys.length) {
          const kf = f.addFolder(S.controls.keys);
          for (const k of m.keys) {
            const du = display(k.unit);
            const obj = { v: `${k.axis} ${Number((k.value * du.k).toPrecision(12))} | ${k.origin.join(' ')} | ${k.vector.join(' ')}` };
            kf.add(obj, 'v').name(`${k.field} ${k.occurrence} [${du.unit}]`).onFinishChange((text) => {
              const [head, o, v] = text.split('|').map((s) => s.trim().split(/[\s,]+/));
              const args = [head[0], Number(head[1]) / du.k, ...o.map(Number), ...v.map(Number)];
              setField('defmapping', m.name, k.field, args, k.occurrence).catch(() => {});
            });
          }
        }
      }
    }
  };
  subscribe((what) => { if (['doc', 'current', 'selection'].includes(what)) setTimeout(rebuild, 0); });
}
