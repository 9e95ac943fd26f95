// panel_file.js - the file: its name and state, undo, redo, save, save as, reload; and the
// bar that asks, when another program changed the file, whether to reload or overwrite.
import { S } from './strings.js';
import { store, subscribe, currentDoc } from './store.js';
import * as act from './actions.js';

export function filePanel(gui) {
  const folder = gui.addFolder(S.panels.file);
  const info = { path: '', state: '' };
  folder.add(info, 'path').name(S.file.path).disable();
  folder.add(info, 'state').name(S.file.state).disable();
  const buttons = {
    undo: () => act.undo().catch(() => {}),
    redo: () => act.redo().catch(() => {}),
    save: () => act.save().catch(() => {}),
    saveAs: () => { const n = prompt(S.file.saveAsPrompt); if (n) act.saveAs(n).catch(() => {}); },
    reload: () => act.reload().catch(() => {}),
  };
  const cs = {};
  for (const k of Object.keys(buttons)) cs[k] = folder.add(buttons, k).name(S.file[k]);
  const bar = document.getElementById('conflict');
  document.getElementById('conflict-reload').textContent = S.reload;
  document.getElementById('conflict-overwrite').textContent = S.overwrite;
  document.getElementById('conflict-reload').onclick = () => act.reload().catch(() => {});
  document.getElementById('conflict-overwrite').onclick = () => act.save(true).catch(() => {});
  subscribe((what) => {
    if (what !== 'doc' && what !== 'current') return;
    const d = currentDoc();
    if (!d) return;
    info.path = d.path;
    info.state = [d.dirty ? 'edited' : 'as on disk', `${d.errors} errors`, `${d.warnings} warnings`,
      d.binary ? S.readOnly : '', d.stale ? S.stale : ''].filter(Boolean).join(', ');
    folder.controllers.forEach((c) => c.updateDisplay());
    cs.undo.enable(d.can_undo);
    cs.redo.enable(d.can_redo);
    cs.save.enable(!d.binary);
    bar.hidden = !d.disk_changed;
    document.getElementById('conflict-text').textContent = S.conflict(d.path);
  });
  return folder;
}
