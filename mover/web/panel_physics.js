// panel_physics.js - every physics field: mass, centre of mass, inertia, density, elasticity,
// viewpoint, bounding volume, initial state and motion bounds; computed values marked.
import { S } from './strings.js';
import { subscribe, currentDoc } from './store.js';
import { addFieldRows } from './fields_ui.js';

export function physicsPanel(gui) {
  const folder = gui.addFolder(S.panels.physics);
  let built = null;
  const rebuild = () => {
    const d = currentDoc();
    if (!d?.physics || built === `${d.doc}:${d.revision}`) return;
    built = `${d.doc}:${d.revision}`;
    for (const c of [...folder.controllers]) c.destroy();
    addFieldRows(folder, 'defphysics', d.physics);
  };
  // Built after the messages already waiting (the geometry first: the view before the panels).
  subscribe((what) => { if (what === 'doc' || what === 'current') setTimeout(rebuild, 0); });
  return folder;
}
