// validate.mjs - every glTF and GLB named on the command line through the Khronos
// glTF-Validator (npm gltf-validator, locked in package-lock.json): any error fails.
// Warnings and infos are printed (the KHR physics drafts are "unsupported extensions" to it).
//   node tests/interop/validate.mjs FILE...
import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import path from 'node:path';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');

let failed = 0;
for (const file of process.argv.slice(2)) {
    const bytes = new Uint8Array(await readFile(file));
    const report = await validator.validateBytes(bytes, {
        uri: path.basename(file),
        maxIssues: 100,
        externalResourceFunction: (uri) => readFile(path.join(path.dirname(file), decodeURIComponent(uri))),
    });
    const { numErrors, numWarnings, numInfos } = report.issues;
    const codes = [...new Set(report.issues.messages.map((m) => m.code))].join(', ');
    console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos${codes ? ` (${codes})` : ''}`);
    for (const m of report.issues.messages)
        if (m.severity === 0) console.log(`  error ${m.code} at ${m.pointer ?? ''}: ${m.message}`);
    if (numErrors > 0) failed++;
}
const n = process.argv.length - 2;
console.log(`gltf-validator ${validator.version()}: ${n - failed} passed, ${failed} failed`);
process.exit(failed || n === 0 ? 1 : 0);
