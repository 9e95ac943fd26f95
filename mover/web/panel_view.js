// panel_view.js - the camera presets and what the view shows.
import { S } from './strings.js';
import { store, update } from './store.js';

export function viewPanel(gui, view) {
  const folder = gui.addFolder(S.panels.view);
  viewFolder = folder;
  const presets = { [S.view.front]: 'front', [S.view.side]: 'side', [S.view.top]: 'top',
    [S.view.threeQuarter]: 'three-quarter', [S.view.viewpoint]: 'viewpoint' };
  const v = store.view;
  folder.add(v, 'preset', presets).name(S.view.preset).onChange((p) => { view.preset(p); update('view'); });
  for (const k of ['wireframe', 'normals', 'sphere', 'box', 'com', 'viewpointMarker', 'thresholds', 'forces', 'controls', 'grid', 'axes'])
    folder.add(v, k).name(S.view[k]).onChange(() => update('view'));
  return folder;
}

// For scripts and tests: choose a preset or switch a toggle as the panel would.
let viewFolder = null;
export function setView(view, changes) {
  Object.assign(store.view, changes);
  if (changes.preset) view.preset(changes.preset);
  if (viewFolder) viewFolder.controllers.forEach((c) => c.updateDisplay());
  update('view');
}
