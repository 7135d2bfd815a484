// The JSON Schemas of docs/schemas (draft 2020-12) compiled with Ajv in strict mode, and helpers
// that validate real outputs against them with messages that say what failed where.
import fs from 'node:fs';
import path from 'node:path';
import Ajv2020 from 'ajv/dist/2020.js';
import { repoRoot } from './server_process.mjs';

export const schemaDir = path.join(repoRoot, 'docs', 'schemas');
export const DRAFT_2020_12 = 'https://json-schema.org/draft/2020-12/schema';

// Every *.schema.json of docs/schemas, parsed: [{file, schema}].
export function readSchemas() {
  return fs.readdirSync(schemaDir).filter((f) => f.endsWith('.schema.json')).sort()
    .map((file) => ({ file, schema: JSON.parse(fs.readFileSync(path.join(schemaDir, file), 'utf8')) }));
}

// Strict mode (unknown keywords, ignored keywords, required without properties, ... are errors);
// union types are allowed because nullable fields are type [T, "null"].
export function makeAjv() {
  return new Ajv2020({ strict: true, allowUnionTypes: true, allErrors: true });
}

// Ajv with every schema added, and validate(name, value) -> null or a readable error text.
export function loadValidators() {
  const ajv = makeAjv();
  const ids = {};
  for (const { file, schema } of readSchemas()) {
    ajv.addSchema(schema);
    ids[file.replace(/\.schema\.json$/, '')] = schema.$id;
  }
  const compiled = {};
  const get = (name) => {
    if (!ids[name]) throw new Error(`no schema ${name}.schema.json in ${schemaDir}`);
    compiled[name] ??= ajv.getSchema(ids[name]);
    return compiled[name];
  };
  const errorsOf = (name, value) => {
    const v = get(name);
    return v(value) ? null : ajv.errorsText(v.errors, { separator: '; ', dataVar: name });
  };
  return { ajv, ids, get, errorsOf };
}

// Validates every non-blank line of a JSON Lines file against `name` (the reader skips blank
// lines). Returns {lines, byType, failures: ["FILE:LINE: why", ...] (at most `keep`)}.
export function validateJsonl(v, name, file, keep = 5) {
  const text = fs.readFileSync(file, 'utf8');
  const byType = {};
  const failures = [];
  let lines = 0, failed = 0;
  text.split('\n').forEach((raw, i) => {
    const line = raw.replace(/\r$/, '');
    if (!line.trim()) return;
    lines += 1;
    let value;
    try {
      value = JSON.parse(line);
    } catch (e) {
      failed += 1;
      if (failures.length < keep) failures.push(`${file}:${i + 1}: not JSON (${e.message})`);
      return;
    }
    byType[value?.type] = (byType[value?.type] ?? 0) + 1;
    const why = v.errorsOf(name, value);
    if (why) {
      failed += 1;
      if (failures.length < keep) failures.push(`${file}:${i + 1}: ${why}: ${line.slice(0, 200)}`);
    }
  });
  if (failed > failures.length) failures.push(`... ${failed - failures.length} more failing lines`);
  return { lines, byType, failures };
}
