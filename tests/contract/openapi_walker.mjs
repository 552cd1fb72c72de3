// A small OpenAPI 3.1 walker for the contract checks: finds the operation a
// request is for, the response object a status selects, and compiles the
// schemas of the spec with ajv (JSON Schema 2020-12, the dialect of OAS 3.1).
import Ajv2020 from 'ajv/dist/2020.js';
import addFormats from 'ajv-formats';

const SPEC_ID = 'https://mecanumd.invalid/openapi.json';
export const METHODS = ['get', 'put', 'post', 'delete', 'options', 'head', 'patch', 'trace'];

// JSON pointer segment escaping (RFC 6901).
const escape = (segment) => String(segment).replaceAll('~', '~0').replaceAll('/', '~1');
export const pointer = (...segments) => '/' + segments.map(escape).join('/');

// "application/json; charset=utf-8" -> {type: "application/json", params: {charset: "utf-8"}}
export function parseMediaType(text) {
  if (text === undefined || text === null || text === '') return null;
  const [type, ...rest] = String(text).split(';');
  const params = {};
  for (const p of rest) {
    const eq = p.indexOf('=');
    if (eq < 0) continue;
    params[p.slice(0, eq).trim().toLowerCase()] = p.slice(eq + 1).trim().replace(/^"(.*)"$/, '$1');
  }
  return { type: type.trim().toLowerCase(), params };
}

// The content key of `content` that `actual` (a Content-Type) matches: the
// same media type (or a range like text/*) and every parameter the key names.
export function matchContent(content, actual) {
  const got = parseMediaType(actual);
  if (!got) return null;
  for (const key of Object.keys(content ?? {})) {
    const want = parseMediaType(key);
    const [wt, ws] = want.type.split('/');
    const [gt, gs] = got.type.split('/');
    const typeOk = (wt === '*' || wt === gt) && (ws === '*' || ws === gs);
    const paramsOk = Object.entries(want.params).every(([k, v]) => got.params[k] === v);
    if (typeOk && paramsOk) return key;
  }
  return null;
}

export const isJsonMedia = (type) => type === 'application/json' || /^application\/[a-z0-9.+-]*\+json$/.test(type);

export class Spec {
  constructor(doc) {
    if (!String(doc.openapi).startsWith('3.1.')) throw new Error(`expected an OpenAPI 3.1 document, got ${doc.openapi}`);
    this.doc = doc;
    // strictNumbers: NaN and Infinity (what JSON.parse makes of 1e400) are not numbers.
    this.ajv = new Ajv2020({ allErrors: true, strict: false, strictNumbers: true, validateFormats: true });
    addFormats(this.ajv);
    this.ajv.addSchema(doc, SPEC_ID);
    this.validators = new Map();
    this.templates = Object.keys(doc.paths).map((template) => ({
      template,
      regex: new RegExp('^' + template.split(/\{[^}]+\}/).map((s) => s.replace(/[.*+?^${}()|[\]\\]/g, '\\$&')).join('[^/]+') + '$'),
    }));
  }

  // A validator for the schema at `ptr` (a JSON pointer into the document).
  validator(ptr) {
    if (!this.validators.has(ptr)) this.validators.set(ptr, this.ajv.compile({ $ref: SPEC_ID + '#' + ptr }));
    return this.validators.get(ptr);
  }

  // Follows one local $ref of a non-schema object (a response, a parameter).
  resolve(obj, ptr) {
    let o = obj;
    let p = ptr;
    while (o && typeof o.$ref === 'string') {
      if (!o.$ref.startsWith('#/')) throw new Error(`only local $refs are supported: ${o.$ref}`);
      p = o.$ref.slice(1);
      o = p.split('/').slice(1).reduce((acc, s) => acc?.[s.replaceAll('~1', '/').replaceAll('~0', '~')], this.doc);
    }
    return { obj: o, ptr: p };
  }

  // The path template a concrete path matches (literal templates first).
  matchPath(path) {
    const exact = this.templates.find((t) => t.template === path);
    if (exact) return exact.template;
    return this.templates.find((t) => t.regex.test(path))?.template ?? null;
  }

  operations() {
    const out = [];
    for (const [template, item] of Object.entries(this.doc.paths)) {
      for (const method of METHODS) {
        if (item[method]) out.push({ template, method, op: item[method], ptr: pointer('paths', template, method) });
      }
    }
    return out;
  }

  // The response object for `status` of an operation: the exact code, then "4XX", then "default".
  response(op, opPtr, status) {
    const keys = [String(status), `${String(status)[0]}XX`, 'default'];
    for (const key of keys) {
      if (op.responses?.[key]) return this.resolve(op.responses[key], `${opPtr}/responses/${escape(key)}`);
    }
    return null;
  }
}
