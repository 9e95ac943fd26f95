// inline.mjs - a build tool: the page's HTML with boot.js inlined where index.html names it
// (<script src="/boot.js"></script>), so that the page's first script runs as the HTML is
// parsed instead of a request later (on a loaded machine a request to offc took 50 ms and
// more); and the Content-Security-Policy source that allows exactly that script (its
// SHA-256: 'sha256-BASE64'), which the Makefile gives mover/server.c.  Run by the Makefile with Node at build time.
//   usage: node mover/tools/inline.mjs OUT.html OUT.csp index.html boot.js
import { createHash } from 'node:crypto';
import { readFileSync, writeFileSync } from 'node:fs';

const [outHtml, outCsp, html, boot] = process.argv.slice(2);
if (!boot) {
  console.error('usage: node mover/tools/inline.mjs OUT.html OUT.csp index.html boot.js');
  process.exit(2);
}
const page = readFileSync(html, 'utf8');
const script = readFileSync(boot, 'utf8');
const tag = '<script src="/boot.js"></script>';
if (page.split(tag).length !== 2) {
  console.error(`inline.mjs: ${html} must name ${tag} exactly once`);
  process.exit(1);
}
if (/<\/script|<!--/i.test(script)) {
  console.error(`inline.mjs: ${boot} holds "</script" or "<!--", which would end or hide it in the HTML`);
  process.exit(1);
}
// The hash is of the element's text exactly as it is in the HTML (CSP Level 2, "hash-source").
const hash = createHash('sha256').update(script, 'utf8').digest('base64');
writeFileSync(outHtml, page.replace(tag, () => `<script>${script}</script>`));
writeFileSync(outCsp, `'sha256-${hash}'\n`);
