// The response validator catches what it claims to: each exchange below breaks
// server/openapi.json in one way and must be reported, each conforming one
// must pass (node --test; ctest contract_validator_selftest).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const spec = join(here, '../../server/openapi.json');
const error = (code, field = null) => JSON.stringify({ error: { code, message: 'A sentence.', field } });
const json = { 'content-type': 'application/json' };
const x = (method, path, status, responseBody, extra = {}) => ({
  method, path, status, request_content_type: null, request_body: '', response_headers: json, response_body: responseBody, ...extra,
});
const post = (path, body, status, responseBody, type = 'application/json', headers = json) =>
  x('POST', path, status, responseBody, { request_content_type: type, request_body: body, response_headers: headers });

function validate(exchanges) {
  const dir = mkdtempSync(join(tmpdir(), 'contract-selftest-'));
  const log = join(dir, 'log.jsonl');
  writeFileSync(log, exchanges.map((e) => JSON.stringify(e)).join('\n') + '\n');
  try {
    return { code: 0, out: execFileSync(process.execPath, [join(here, 'validate_responses.mjs'), '--spec', spec, '--log', log], { encoding: 'utf8' }) };
  } catch (e) {
    return { code: e.status, out: e.stdout };
  }
}

const conforming = {
  'region with an infinite wz is refused': x('GET', '/api/v1/limits/region?wz=inf', 400, error('not_finite', 'wz')),
  'a static file': x('GET', '/js/app.js', 200, 'export {};', { response_headers: { 'content-type': 'text/javascript' } }),
  '405 with the documented methods': x('DELETE', '/api/v1/state', 405, error('method_not_allowed'), { response_headers: { ...json, allow: 'GET, HEAD' } }),
  'an unknown path': x('GET', '/api/v1/teleport', 404, error('not_found')),
  'a merge patch accepted': { ...x('PATCH', '/api/v1/config', 409, error('start_only_field', '/loop/rate_hz')), request_content_type: 'application/merge-patch+json', request_body: '{"loop":{"rate_hz":500}}' },
  'a wrong wheel count the schema cannot see': post('/api/v1/cmd/wheels', '{"wheel_speeds_rad_s":[1,2,3]}', 400, error('wrong_wheel_count', 'wheel_speeds_rad_s')),
};
const broken = {
  'an undocumented status': [x('GET', '/api/v1/state', 418, '{}'), /status 418 is not documented/],
  '405 with another Allow': [x('DELETE', '/api/v1/state', 405, error('method_not_allowed'), { response_headers: { ...json, allow: 'GET, POST' } }), /Allow/],
  'a spec-valid twist refused': [post('/api/v1/cmd/twist', '{"vx":0.1}', 400, error('not_finite', 'vx')), /valid against the spec was refused/],
  'an all-zero max-twist accepted': [post('/api/v1/limits/max-twist', '{"vx":0}', 200, JSON.stringify({ scale: 0, twist: { vx: 0, vy: 0, wz: 0 }, limiting_wheels: [] })), /spec refuses was accepted/],
  'an overflowing number accepted': [post('/api/v1/cmd/twist', '{"vx":1e400}', 200, JSON.stringify({ accepted: true, wheel_speeds_rad_s: [0, 0, 0, 0], scale: 1, twist: { vx: 0, vy: 0, wz: 0 } })), /spec refuses was accepted/],
  '415 for the merge-patch media type': [{ ...x('PATCH', '/api/v1/config', 415, error('unsupported_media_type')), request_content_type: 'application/merge-patch+json', request_body: '{}' }, /415 for a documented request media type/],
  'text/plain patch not refused 415': [{ ...x('PATCH', '/api/v1/config', 400, error('invalid_config', '/x')), request_content_type: 'text/plain', request_body: '{}' }, /expected 415/],
  'an error without its field': [x('GET', '/api/v1/teleport', 404, JSON.stringify({ error: { code: 'not_found', message: 'No.' } })), /required property 'field'/],
  '401 without WWW-Authenticate': [post('/api/v1/cmd/stop', '', 401, error('unauthorized'), ''), /missing header WWW-Authenticate/],
  'state as text/plain': [x('GET', '/api/v1/state', 200, '{}', { response_headers: { 'content-type': 'text/plain' } }), /Content-Type/],
  'a 404 on a documented path': [x('GET', '/api/v1/kinematics/forward', 404, error('not_found')), /405|404 on/],
};

test('conforming exchanges pass', () => {
  const r = validate(Object.values(conforming));
  assert.equal(r.code, 0, r.out);
  assert.match(r.out, new RegExp(`${Object.keys(conforming).length} passed, 0 failed`));
});

for (const [name, [exchange, why]] of Object.entries(broken)) {
  test(`reported: ${name}`, () => {
    const r = validate([exchange]);
    assert.equal(r.code, 1, r.out);
    assert.match(r.out, why);
  });
}

test('an empty log fails', () => {
  const r = validate([]);
  assert.notEqual(r.code, 0);
});
