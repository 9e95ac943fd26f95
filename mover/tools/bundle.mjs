// bundle.mjs - a build tool: the page's ES modules (mover/web/main.js and all it imports) and
// the npm modules they use, as one minified ES module, so the page makes one request for its
// script and the browser parses a third of the bytes.  Run by the Makefile with Node at build
// time only (esbuild, pinned in package-lock.json); nothing of it runs in offc.
//   usage: node mover/tools/bundle.mjs OUT.js ENTRY.js URLPATH=FILE...
// Each URLPATH=FILE maps an import of an embedded path ("/vendor/three.module.js") to the npm
// file it is (the Makefile's MOVER_VENDOR table); any other "/vendor/" import is an error.
// The three.js add-ons' own `from 'three'` resolves to the same file through the package's
// exports, so there is one copy of three.js.
import { build } from 'esbuild';
import path from 'node:path';

const [out, entry, ...pairs] = process.argv.slice(2);
if (!out || !entry) {
  console.error('usage: node mover/tools/bundle.mjs OUT.js ENTRY.js URLPATH=FILE...');
  process.exit(2);
}
const vendor = new Map(pairs.map((p) => { const i = p.indexOf('='); return [p.slice(0, i), path.resolve(p.slice(i + 1))]; }));

const embedded = {
  name: 'embedded-paths',
  setup(b) {
    b.onResolve({ filter: /^\/vendor\// }, (a) => {
      const file = vendor.get(a.path);
      return file ? { path: file } : { errors: [{ text: `${a.path}: not an embedded npm file (the Makefile's MOVER_VENDOR)` }] };
    });
  },
};

try {
  await build({
    entryPoints: [entry], outfile: out, bundle: true, format: 'esm', minify: true, target: 'es2022',
    legalComments: 'eof', charset: 'utf8', logLevel: 'warning', plugins: [embedded],
  });
} catch {
  process.exit(1); // esbuild has printed why
}
