// diagnostics_view.js - the lint diagnostics of the current text, each with its line; a click
// shows the line in the source.  Textures that cannot be drawn are listed first, with why.
import { S } from './strings.js';
import { store, subscribe, currentDoc } from './store.js';

export function diagnosticsView(root, source) {
  root.querySelector('h2').textContent = S.diagnostics;
  const list = root.querySelector('ol');
  subscribe((what) => {
    if (what !== 'doc' && what !== 'current' && what !== 'texture-error') return;
    const d = currentDoc();
    if (!d) return;
    list.replaceChildren();
    // A texture that cannot be drawn says why (its polygons are drawn untextured).
    for (const t of d.textures || []) {
      if (t.ok) continue;
      const li = document.createElement('li');
      li.className = 'warning texture';
      li.textContent = `${S.textureProblem}: ${t.message}`;
      list.appendChild(li);
    }
    for (const [key, message] of Object.entries(store.textureErrors || {})) {
      if (!key.startsWith(`${store.current}:`)) continue;
      const li = document.createElement('li');
      li.className = 'warning texture';
      li.textContent = `${S.textureProblem}: ${message}`;
      list.appendChild(li);
    }
    if (!d.diagnostics.length && !list.children.length) {
      const li = document.createElement('li');
      li.className = 'note';
      li.textContent = S.noDiagnostics;
      list.appendChild(li);
    }
    for (const g of d.diagnostics) {
      const li = document.createElement('li');
      li.className = g.severity;
      li.textContent = `${g.line ? `${g.line}:${g.column}: ` : ''}${g.severity}: ${g.message}${g.hint ? ` (${g.hint})` : ''} [${g.rule}]`;
      li.dataset.line = g.line;
      li.onclick = () => source.show(g.line);
      list.appendChild(li);
    }
  });
}
