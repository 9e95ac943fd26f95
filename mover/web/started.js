// started.js - main.js's first import, so the first code of the bundle to run: the mark of
// the bundle having been fetched, parsed and compiled, before its modules (three.js first)
// are evaluated (the benchmark's "bundle parsed", docs/mover.md).
performance.mark('mover:bundle');
