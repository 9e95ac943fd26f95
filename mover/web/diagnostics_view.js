// diagnostics_view.js - the lint diagnostics of the current text, each with its line; a click
// shows the line in the source.
import { S } from './strings.js';
import { subscribe, currentDoc } from './store.js';

export function diagnosticsView(root, source) {
  root.querySelector('h2').textContent = S.diagnostics;
  const list = root.querySelector('ol');
  subscribe((what) => {
    if (what !== 'doc' && what !== 'current') return;
    const d = currentDoc();
    if (!d) return;
    list.replaceChildren();
    if (!d.diagnostics.length) {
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
