#!/usr/bin/env node
// The project's own rules for server/openapi.json, beyond the linter's: every
// operation documents every answer the server can give it, so a new endpoint
// cannot leave out the edge's refusals.
//   - every operation: an operationId, and 400, 405, 408, 411, 413, 414, 421,
//     431, 500 and 503 (the HTTP edge and the router answer these for any route);
//   - every operation that needs the token when one is set (security not []): 401
//     with the WWW-Authenticate header;
//   - every operation that is not a GET: 403 (the Origin check);
//   - every operation with a requestBody: 415, and application/json among its media types;
//   - every error response: the shared Error schema as application/json;
//   - every object schema under components: its properties, and required names that exist.
//
//   node check_spec.mjs server/openapi.json
import { readFileSync } from 'node:fs';
import { Spec } from './openapi_walker.mjs';

const file = process.argv[2];
if (!file) {
  console.error('usage: check_spec.mjs openapi.json');
  process.exit(2);
}
const spec = new Spec(JSON.parse(readFileSync(file, 'utf8')));
const problems = [];
const ALWAYS = ['400', '405', '408', '411', '413', '414', '421', '431', '500', '503'];
const ERROR_REF = '#/components/schemas/Error';

const errorSchemaOk = (response) => {
  const schema = response.content?.['application/json']?.schema;
  if (!schema) return false;
  if (schema.$ref === ERROR_REF) return true;
  return (schema.oneOf ?? []).some((s) => s.$ref === ERROR_REF);
};

let count = 0;
for (const { template, method, op, ptr } of spec.operations()) {
  count++;
  const name = `${method.toUpperCase()} ${template}`;
  const need = [...ALWAYS];
  const open = Array.isArray(op.security) && op.security.length === 0;
  if (!open) need.push('401');
  if (method !== 'get') need.push('403');
  if (op.requestBody) {
    need.push('415');
    const rb = spec.resolve(op.requestBody, `${ptr}/requestBody`).obj;
    if (!rb.content?.['application/json']) problems.push(`${name}: the requestBody does not list application/json`);
  }
  if (!op.operationId) problems.push(`${name}: no operationId`);
  for (const status of need) {
    if (!op.responses?.[status]) problems.push(`${name}: ${status} is not documented`);
  }
  for (const [status, raw] of Object.entries(op.responses ?? {})) {
    const response = spec.resolve(raw, `${ptr}/responses/${status}`).obj;
    if (Number(status) >= 400 && !errorSchemaOk(response)) problems.push(`${name}: ${status} does not answer the Error schema`);
    if (Number(status) < 300 && !response.content) problems.push(`${name}: ${status} documents no content`);
  }
  if (!open) {
    const r401 = op.responses?.['401'] && spec.resolve(op.responses['401'], `${ptr}/responses/401`).obj;
    if (r401 && !r401.headers?.['WWW-Authenticate']) problems.push(`${name}: 401 does not document WWW-Authenticate`);
  }
}

// Object schemas: real properties, required names that exist (through allOf).
const schemas = spec.doc.components?.schemas ?? {};
const propsOf = (s) => {
  const own = Object.keys(s?.properties ?? {});
  const inherited = (s?.allOf ?? []).flatMap((part) => propsOf(part.$ref ? schemas[part.$ref.split('/').pop()] : part));
  return [...own, ...inherited];
};
const walk = (s, where) => {
  if (!s || typeof s !== 'object') return;
  if (s.type === 'object' || (Array.isArray(s.type) && s.type.includes('object'))) {
    const props = propsOf(s);
    if (!props.length && s.maxProperties !== 0 && !s.additionalProperties) problems.push(`${where}: an object schema with no properties`);
    for (const r of s.required ?? []) if (!props.includes(r)) problems.push(`${where}: required "${r}" is not a property`);
  }
  for (const [k, v] of Object.entries(s)) {
    if (k === 'properties') for (const [p, ps] of Object.entries(v)) walk(ps, `${where}.${p}`);
    else if (['items', 'not'].includes(k)) walk(v, `${where}.${k}`);
    else if (['allOf', 'oneOf', 'anyOf'].includes(k)) v.forEach((ps, i) => walk(ps, `${where}.${k}[${i}]`));
  }
};
for (const [name, s] of Object.entries(schemas)) walk(s, name);

for (const p of problems) console.log(`FAIL ${p}`);
console.log(`${count} operations and ${Object.keys(schemas).length} schemas checked`);
console.log(`${problems.length ? 0 : 1} passed, ${problems.length ? 1 : 0} failed`);
process.exit(problems.length ? 1 : 0);
