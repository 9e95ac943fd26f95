// panel_forces.js - the paper's force interface (its Figure 6): the local forces listed, added,
// duplicated, deleted; the selected one's every field, its gizmo and click-to-place; the
// global forces likewise.
import { S } from './strings.js';
import { store, update, subscribe, currentDoc } from './store.js';
import { addFieldRows } from './fields_ui.js';
import * as act from './actions.js';

export function forcesPanel(gui) {
  const folder = gui.addFolder(S.panels.forces);
  const globals = gui.addFolder(S.panels.globals);
  let built = null;
  const rebuild = () => {
    const d = currentDoc();
    if (!d?.forces) return;
    const key = `${d.doc}:${d.revision}:${store.selection.force}:${store.selection.global}:${store.gizmo}`;
    if (key === built) return;
    built = key;
    for (const c of [...folder.controllers]) c.destroy();
    for (const f of [...folder.folders]) f.destroy();
    const names = d.forces.map((f) => f.name);
    // A name not (yet) in the document, such as a force just added whose state is on its
    // way, is kept: the list shows the first force meanwhile.
    if (store.selection.force === null && names.length) store.selection.force = names[0];
    const sel = { force: names.includes(store.selection.force) ? store.selection.force : names[0] ?? S.forces.none,
      gizmo: store.gizmo };
    folder.add(sel, 'force', names.length ? names : [S.forces.none]).name(S.forces.select)
      .onChange((n) => update('selection', { selection: { ...store.selection, force: n } }));
    const ops = {
      add: () => {
        const name = act.freshName('new_force', names);
        act.addBlock('defforce', name, [{ field: 'force_direction', args: [1, 0, 0] }, { field: 'force_magnitude', args: [0] }])
          .then(() => update('selection', { selection: { ...store.selection, force: name } })).catch(() => {});
      },
      duplicate: () => {
        const f = d.forces.find((x) => x.name === store.selection.force);
        if (!f) return;
        const name = act.freshName(`${f.name}_copy`, names);
        act.addBlock('defforce', name, act.copyFields(f))
          .then(() => update('selection', { selection: { ...store.selection, force: name } })).catch(() => {});
      },
      remove: () => { if (store.selection.force) act.removeBlock('defforce', store.selection.force).catch(() => {}); },
    };
    folder.add(ops, 'add').name(S.forces.add);
    folder.add(ops, 'duplicate').name(S.forces.duplicate);
    folder.add(ops, 'remove').name(S.forces.remove);
    folder.add(sel, 'gizmo', { [S.forces.gizmoOff]: 'off', [S.forces.gizmoMove]: 'move', [S.forces.gizmoRotate]: 'rotate',
      [S.forces.place]: 'place' }).name(S.forces.gizmo).onChange((g) => update('gizmo', { gizmo: g }));
    const f = d.forces.find((x) => x.name === store.selection.force);
    if (f) addFieldRows(folder.addFolder(f.name), 'defforce', f);

    for (const c of [...globals.controllers]) c.destroy();
    for (const g of [...globals.folders]) g.destroy();
    const gnames = d.globals.map((g) => g.name);
    if (store.selection.global === null && gnames.length) store.selection.global = gnames[0];
    const gsel = { g: gnames.includes(store.selection.global) ? store.selection.global : gnames[0] ?? S.forces.none };
    globals.add(gsel, 'g', gnames.length ? gnames : [S.forces.none]).name(S.forces.selectGlobal)
      .onChange((n) => update('selection', { selection: { ...store.selection, global: n } }));
    const gops = {
      add: () => act.addBlock('defglobalforce', act.freshName('gravity', gnames),
        [{ field: 'force_type', args: ['gravity'] }, { field: 'acceleration', args: [9.80665] }]).catch(() => {}),
      remove: () => { if (store.selection.global) act.removeBlock('defglobalforce', store.selection.global).catch(() => {}); },
    };
    globals.add(gops, 'add').name(S.forces.addGlobal);
    globals.add(gops, 'remove').name(S.forces.remove);
    const g = d.globals.find((x) => x.name === store.selection.global);
    if (g) addFieldRows(globals.addFolder(g.name), 'defglobalforce', g);
  };
  subscribe((what) => { if (['doc', 'current', 'selection', 'gizmo'].includes(what)) setTimeout(rebuild, 0); });
  return folder;
}
