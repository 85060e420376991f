#!/usr/bin/env node
// Validates JSON documents against a JSON Schema (draft 2020-12) with Ajv.
// usage: validate-json.mjs SCHEMA.json FILE.json...   exit 0 valid, 1 invalid, 2 usage/IO error
import { readFileSync } from 'node:fs';
import Ajv2020 from 'ajv/dist/2020.js';

const [schemaPath, ...files] = process.argv.slice(2);
if (!schemaPath || files.length === 0) {
  console.error('usage: validate-json.mjs SCHEMA.json FILE.json...');
  process.exit(2);
}
let schema;
try {
  schema = JSON.parse(readFileSync(schemaPath, 'utf8'));
} catch (e) {
  console.error(`${schemaPath}: ${e.message}`);
  process.exit(2);
}
const ajv = new Ajv2020({ allErrors: true, strict: false });
const validate = ajv.compile(schema);
let bad = 0;
for (const file of files) {
  let doc;
  try {
    doc = JSON.parse(readFileSync(file, 'utf8'));
  } catch (e) {
    console.error(`${file}: ${e.message}`);
    process.exit(2);
  }
  if (validate(doc)) {
    console.log(`${file}: valid`);
  } else {
    bad++;
    for (const err of validate.errors) console.log(`${file}: ${err.instancePath || '/'} ${err.message}`);
  }
}
process.exit(bad ? 1 : 0);
