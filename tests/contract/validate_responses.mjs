#!/usr/bin/env node
// Validates every exchange the REST suite logged (MECANUMD_CONTRACT_LOG, one
// JSON line per request and reply; tests/server/support/mecanumd_process.cpp)
// against server/openapi.json:
//   - the status is documented for the operation (or, for a request no
//     operation matches, in x-mecanumd-unrouted-responses; 405 also needs the
//     Allow header to list exactly the documented methods);
//   - the reply's Content-Type is one the response documents, its body is
//     valid against that schema, and the documented required headers are there;
//   - the request side agrees with the schema both ways: a request valid
//     against the operation's requestBody and parameters is not refused with
//     400 (save the codes the operation lists in
//     x-mecanumd-schema-valid-400-codes, rules that depend on the running robot),
//     an invalid one is never answered 2xx, and 415 comes exactly when the
//     media type is not one the requestBody lists.
//
//   node validate_responses.mjs --spec server/openapi.json --log exchanges.jsonl
// Exit 0 when every exchange conforms, 1 with one line per mismatch otherwise.
import { readFileSync, existsSync } from 'node:fs';
import { parseArgs } from 'node:util';
import { Spec, matchContent, parseMediaType, isJsonMedia, pointer } from './openapi_walker.mjs';

const { values: args } = parseArgs({ options: { spec: { type: 'string' }, log: { type: 'string' } } });
if (!args.spec || !args.log) {
  console.error('usage: validate_responses.mjs --spec openapi.json --log exchanges.jsonl');
  process.exit(2);
}
if (!existsSync(args.log)) {
  console.error(`validate_responses: no exchange log at ${args.log}: run the REST suite (ctest -L rest) with MECANUMD_CONTRACT_LOG set`);
  process.exit(1);
}
const spec = new Spec(JSON.parse(readFileSync(args.spec, 'utf8')));
const unrouted = spec.doc['x-mecanumd-unrouted-responses']?.responses ?? {};
const unroutedPtr = pointer('x-mecanumd-unrouted-responses', 'responses');

// Statuses given before the route looks at the body or the query: the request
// side is not judged for them.
const REFUSED_BEFORE_BODY = new Set([401, 403, 405, 408, 411, 413, 414, 421, 431, 500, 503]);
const OK = (s) => s >= 200 && s < 300;
const SUCCESS_FOR_QUERY = /^-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?$/;

const bodyOf = (x, key) => (x[`${key}_base64`] !== undefined ? { bytes: Buffer.from(x[`${key}_base64`], 'base64'), utf8: false } : { bytes: Buffer.from(x[key] ?? '', 'utf8'), utf8: true });
const ajvErrors = (v) => (v.errors ?? []).slice(0, 3).map((e) => `${e.instancePath || '/'} ${e.message}`).join('; ');

function checkResponse(problems, x, response, respPtr, { allowAnyContent = false } = {}) {
  const headers = x.response_headers ?? {};
  for (const [name, h] of Object.entries(response.headers ?? {})) {
    const value = headers[name.toLowerCase()];
    if (value === undefined) {
      if (h.required) problems.push(`missing header ${name}`);
      continue;
    }
    if (h.schema) {
      const v = spec.validator(`${respPtr}/headers/${name.replaceAll('~', '~0').replaceAll('/', '~1')}/schema`);
      if (!v(value)) problems.push(`header ${name}: ${ajvErrors(v)}`);
    }
  }
  const body = bodyOf(x, 'response_body');
  if (x.method === 'HEAD') return;
  if (!response.content) {
    if (body.bytes.length) problems.push(`a body where the response documents none`);
    return;
  }
  if (allowAnyContent) return;
  const contentType = headers['content-type'];
  const key = matchContent(response.content, contentType);
  if (!key) {
    problems.push(`Content-Type ${JSON.stringify(contentType ?? null)} is not one of ${Object.keys(response.content).join(', ')}`);
    return;
  }
  if (!response.content[key].schema) return;
  const v = spec.validator(`${respPtr}/content/${key.replaceAll('~', '~0').replaceAll('/', '~1')}/schema`);
  let value;
  if (isJsonMedia(parseMediaType(key).type)) {
    try {
      value = JSON.parse(body.bytes.toString('utf8'));
    } catch (e) {
      problems.push(`body is not JSON: ${e.message}`);
      return;
    }
  } else {
    value = body.bytes.toString('utf8');
  }
  if (!v(value)) problems.push(`body does not match the schema: ${ajvErrors(v)}`);
}

// Is the request valid against the operation's requestBody and query
// parameters? Returns {valid, reason, mediaOk}.
function judgeRequest(op, opPtr, x) {
  const url = new URL(x.path, 'http://host');
  const params = (op.parameters ?? []).map((p, i) => spec.resolve(p, `${opPtr}/parameters/${i}`));
  for (const key of new Set(url.searchParams.keys())) {
    if (!params.some(({ obj }) => obj.in === 'query' && obj.name === key)) return { valid: false, reason: `query parameter ${key} is not documented` };
  }
  for (const { obj: p, ptr } of params) {
    if (p.in !== 'query') continue;
    const raw = url.searchParams.get(p.name);
    if (raw === null) {
      if (p.required) return { valid: false, reason: `query parameter ${p.name} is required` };
      continue;
    }
    const type = p.schema?.type;
    const value = type === 'number' || type === 'integer' ? (SUCCESS_FOR_QUERY.test(raw) ? Number(raw) : raw) : raw;
    const v = spec.validator(`${ptr}/schema`);
    if (!v(value)) return { valid: false, reason: `query parameter ${p.name}: ${ajvErrors(v)}` };
  }
  const body = bodyOf(x, 'request_body');
  const rb = op.requestBody ? spec.resolve(op.requestBody, `${opPtr}/requestBody`) : null;
  if (!rb) return { valid: true, mediaOk: true };  // the server ignores a body here
  if (body.bytes.length === 0) return rb.obj.required ? { valid: false, reason: 'the requestBody is required', mediaOk: true } : { valid: true, mediaOk: true };
  const key = matchContent(rb.obj.content, x.request_content_type);
  if (!key) return { valid: false, reason: `request media type ${JSON.stringify(x.request_content_type)} is not documented`, mediaOk: false };
  let value;
  try {
    if (!body.utf8) throw new Error('not UTF-8');
    value = JSON.parse(body.bytes.toString('utf8'));
  } catch (e) {
    return { valid: false, reason: `the body is not JSON (${e.message})`, mediaOk: true };
  }
  const v = spec.validator(`${rb.ptr}/content/${key.replaceAll('~', '~0').replaceAll('/', '~1')}/schema`);
  if (!v(value)) return { valid: false, reason: `the body breaks the schema: ${ajvErrors(v)}`, mediaOk: true };
  return { valid: true, mediaOk: true };
}

function errorCode(x) {
  try {
    return JSON.parse(x.response_body ?? '')?.error?.code;
  } catch {
    return undefined;
  }
}

function check(x) {
  const problems = [];
  const path = new URL(x.path, 'http://host').pathname;
  const method = x.method.toLowerCase();
  const template = spec.matchPath(path);
  const item = template ? spec.doc.paths[template] : null;
  const opMethod = method === 'head' ? 'get' : method;
  const op = item?.[opMethod];
  if (!op) {
    // Static files: GET of a path outside /api/ reads a file under web_root.
    const staticRoot = spec.doc.paths['/'];
    if (!template && opMethod === 'get' && !path.startsWith('/api/') && staticRoot?.['x-mecanumd-static-files']) {
      const r = spec.response(staticRoot.get, pointer('paths', '/', 'get'), x.status);
      if (!r) problems.push(`status ${x.status} is not documented for static files (GET /)`);
      else checkResponse(problems, x, r.obj, r.ptr, { allowAnyContent: OK(x.status) });
      return { key: 'static', problems };
    }
    const resp = unrouted[String(x.status)];
    if (!resp) {
      problems.push(`status ${x.status} for a request no operation matches (${template ? 'another method on ' + template : 'no such path'}) is not in x-mecanumd-unrouted-responses`);
    } else {
      const r = spec.resolve(resp, `${unroutedPtr}/${x.status}`);
      checkResponse(problems, x, r.obj, r.ptr);
      if (x.status === 405) {
        if (!template) problems.push('405 on a path the spec does not list (expected 404)');
        else {
          const documented = new Set(Object.keys(item).filter((k) => ['get', 'put', 'post', 'delete', 'patch', 'options', 'trace'].includes(k)).map((k) => k.toUpperCase()));
          if (documented.has('GET')) documented.add('HEAD');
          const allow = new Set(String(x.response_headers?.allow ?? '').split(',').map((s) => s.trim()).filter(Boolean));
          const same = allow.size === documented.size && [...allow].every((m) => documented.has(m));
          if (!same) problems.push(`Allow "${x.response_headers?.allow}" is not the documented methods ${[...documented].join(', ')}`);
        }
      }
      if (x.status === 404 && template) problems.push(`404 on ${template}, which the spec lists (expected 405 or an operation)`);
    }
    return { key: `unrouted ${x.method}`, problems };
  }
  const opPtr = pointer('paths', template, opMethod);
  const key = `${opMethod.toUpperCase()} ${template}`;
  const r = spec.response(op, opPtr, x.status);
  if (!r) {
    problems.push(`status ${x.status} is not documented`);
    return { key, problems };
  }
  checkResponse(problems, x, r.obj, r.ptr);
  const code = errorCode(x);
  if (!REFUSED_BEFORE_BODY.has(x.status) && code !== 'bad_request') {
    const judged = judgeRequest(op, opPtr, x);
    if (x.status === 415 && judged.mediaOk) problems.push(`415 for a documented request media type ${JSON.stringify(x.request_content_type)}`);
    if (x.status !== 415 && judged.mediaOk === false) problems.push(`${x.status} where the media type is undocumented (expected 415: ${judged.reason})`);
    if (judged.valid && x.status === 400 && !(op['x-mecanumd-schema-valid-400-codes'] ?? []).includes(code)) {
      problems.push(`a request valid against the spec was refused with 400 ${code}`);
    }
    if (!judged.valid && OK(x.status)) problems.push(`a request the spec refuses was accepted with ${x.status}: ${judged.reason}`);
  }
  return { key, problems };
}

const lines = readFileSync(args.log, 'utf8').split('\n').filter((l) => l.trim());
let mismatches = 0;
const seen = new Map();
for (const [i, line] of lines.entries()) {
  let x;
  try {
    x = JSON.parse(line);
  } catch (e) {
    console.log(`FAIL line ${i + 1}: not JSON: ${e.message}`);
    mismatches++;
    continue;
  }
  const { key, problems } = check(x);
  const statuses = seen.get(key) ?? new Set();
  statuses.add(x.status);
  seen.set(key, statuses);
  if (problems.length) {
    mismatches++;
    const body = (x.response_body ?? `<base64 ${x.response_body_base64?.length} chars>`).slice(0, 300);
    console.log(`FAIL ${x.method} ${x.path} -> ${x.status} (${x.test ?? 'no test'}): ${problems.join('; ')}\n     reply: ${body}`);
  }
}

const operations = spec.operations();
const unexercised = operations.filter(({ template, method }) => !seen.has(`${method.toUpperCase()} ${template}`));
console.log('\nexchanges per operation (statuses seen):');
for (const [key, statuses] of [...seen.entries()].sort()) console.log(`  ${key}: ${[...statuses].sort().join(', ')}`);
if (unexercised.length) console.log(`operations the suite never called: ${unexercised.map(({ method, template }) => `${method.toUpperCase()} ${template}`).join(', ')}`);
console.log(`\n${lines.length} exchanges checked against ${args.spec}: ${operations.length - unexercised.length} of ${operations.length} operations exercised`);
console.log(`${lines.length - mismatches} passed, ${mismatches} failed`);
if (lines.length === 0) {
  console.error('validate_responses: the exchange log is empty');
  process.exit(1);
}
process.exit(mismatches ? 1 : 0);
