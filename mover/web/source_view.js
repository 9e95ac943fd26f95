// source_view.js - the file's text as it stands, with the lines changed since it was read (or
// saved) highlighted and the lines with diagnostics marked.
import { S } from './strings.js';
import { store, subscribe, currentDoc } from './store.js';

export class SourceView {
  constructor(root) {
    root.querySelector('h2').textContent = S.source;
    this.pre = root.querySelector('pre');
    this.root = root;
    subscribe((what) => { if (what === 'source' || what === 'doc' || what === 'current') this.draw(); });
  }

  draw() {
    const src = store.sources[store.current], d = currentDoc();
    if (!src || !d || src.revision !== d.revision) return;
    const changed = new Set();
    for (const [a, b] of d.changed_lines) for (let l = a; l <= b; l++) changed.add(l);
    const diag = new Set(d.diagnostics.map((g) => g.line));
    const frag = document.createDocumentFragment();
    let expect = 1;
    for (const [first, text] of src.chunks) {
      if (first > expect) frag.appendChild(Object.assign(document.createElement('span'), { className: 'line gap', textContent: '…' }));
      const lines = text.split('\n');
      if (lines.length && lines[lines.length - 1] === '') lines.pop();
      lines.forEach((t, i) => {
        const n = first + i;
        const span = document.createElement('span');
        span.className = `line${changed.has(n) ? ' changed' : ''}${diag.has(n) ? ' diag' : ''}`;
        span.dataset.line = n;
        const ln = document.createElement('span');
        ln.className = 'ln';
        ln.textContent = n;
        span.append(ln, t);
        frag.appendChild(span);
      });
      expect = first + lines.length;
    }
    if (src.partial) frag.appendChild(Object.assign(document.createElement('span'), { className: 'line gap', textContent: S.partialSource(src.lines) }));
    this.pre.replaceChildren(frag);
    const firstChanged = d.changed_lines[0]?.[0];
    if (firstChanged) this.show(firstChanged);
  }

  show(line) {
    const el = this.pre.querySelector(`[data-line="${line}"]`);
    if (el) el.scrollIntoView({ block: 'center' });
  }
}
