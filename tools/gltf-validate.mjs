#!/usr/bin/env node
// Validates a .glb/.gltf with the Khronos glTF-Validator and prints its report as JSON.
// Exit: 0 when the file has no errors (and no warnings with --strict), 1 otherwise, 2 on usage.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const args = process.argv.slice(2);
const strict = args.includes('--strict');
const file = args.find((a) => !a.startsWith('--'));
if (!file) {
  console.error('usage: gltf-validate.mjs [--strict] FILE.glb');
  process.exit(2);
}
const data = new Uint8Array(await readFile(file));
const report = await validator.validateBytes(data, {
  uri: path.basename(file),
  maxIssues: 100,
  externalResourceFunction: (uri) =>
    readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
});
console.log(JSON.stringify(report, null, 2));
const { numErrors, numWarnings } = report.issues;
process.exit(numErrors > 0 || (strict && numWarnings > 0) ? 1 : 0);
