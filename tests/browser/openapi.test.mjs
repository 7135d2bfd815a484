// The OpenAPI document a real `serve` publishes (GET /api/v1/openapi.json), checked as a document
// by an independent validator (@apidevtools/swagger-parser: the OpenAPI 3.0 schema, and every
// $ref resolved), and against the running server's routes: every documented path answers (a real
// id from the server's own lists in place of {id}), GET answers only where GET is documented, and
// the other methods a path lists are the ones the server allows.
// (The responses' bodies against the document's schemas: tests/server/api_openapi_test.cpp.)
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/openapi.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import SwaggerParser from '@apidevtools/swagger-parser';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { makePng } from './png_image.mjs';

const METHODS = ['get', 'put', 'post', 'delete', 'patch', 'head', 'options', 'trace'];

// SwaggerParser.validate dereferences the object it is given in place: always give it a copy.
async function validationError(doc) {
  try {
    await SwaggerParser.validate(structuredClone(doc));
    return null;
  } catch (e) {
    return e;
  }
}

test('the served OpenAPI document is valid and lists the real routes', { timeout: 60000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-openapi-'));
  let server = null;
  try {
    const db = path.join(tmp, 'o.db');
    const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { encoding: 'utf8' }).trim().split('\n').pop().trim();
    server = await startServer({ bin, db, speed: 20 });
    const base = `http://127.0.0.1:${server.port}`;
    // GET /api/v1/floorplan is a 404 until a floor plan is stored: store one, so every GET is real.
    const put = await fetch(`${base}/api/v1/floorplan`, { method: 'PUT', body: makePng(2, 2, () => [0, 0, 0]),
      headers: { 'Content-Type': 'image/png', Authorization: `Bearer ${admin}` } });
    assert.equal(put.status, 200, 'PUT /api/v1/floorplan');
    const res = await fetch(`${base}/api/v1/openapi.json`);
    assert.equal(res.status, 200, 'GET /api/v1/openapi.json');
    assert.match(res.headers.get('content-type') || '', /^application\/json/);
    const doc = await res.json();

    await t.test('the document is the one in the source tree', () => {
      const source = JSON.parse(fs.readFileSync(path.join(repoRoot, 'server/api/openapi.json'), 'utf8'));
      assert.deepEqual(doc, source, 'the served document differs from server/api/openapi.json (rebuild the server?)');
    });

    await t.test('SwaggerParser.validate accepts it', async () => {
      assert.match(String(doc.openapi), /^3\.0\./, 'an OpenAPI 3.0 document');
      const e = await validationError(doc);
      assert.equal(e, null, `SwaggerParser.validate rejected /api/v1/openapi.json:\n${e && e.message}`);
    });

    // The validator must bite: two small, definite breakages of a copy, each rejected for its reason.
    const schemaNames = Object.keys(doc.components?.schemas || {});
    assert.ok(schemaNames.length > 0, 'the document has component schemas');

    await t.test('an empty `required: []` in a schema is rejected', async () => {
      const broken = structuredClone(doc);
      const name = schemaNames[schemaNames.length - 1];
      broken.components.schemas[name].required = [];
      const e = await validationError(broken);
      assert.ok(e, `required: [] in components.schemas.${name} was accepted`);
      assert.match(e.message, /required must NOT have fewer than 1 items/, e.message);
    });

    await t.test('a $ref to a missing component is rejected', async () => {
      const broken = structuredClone(doc);
      const name = schemaNames[0];
      const s = broken.components.schemas[name];
      s.properties = { ...(s.properties || {}), dangling: { $ref: '#/components/schemas/NoSuchSchema' } };
      const e = await validationError(broken);
      assert.ok(e, `a $ref to #/components/schemas/NoSuchSchema in ${name} was accepted`);
      assert.match(e.message, /NoSuchSchema/, e.message);
    });

    await t.test('every documented path is a route of the real server', async (st) => {
      const paths = Object.keys(doc.paths || {});
      assert.ok(paths.length >= 10, `the document lists ${paths.length} paths`);

      // A real id for /api/v1/X/{id}...: the first `id` in the list GET /api/v1/X answers (its
      // first array property), e.g. a run from /api/v1/runs. Null when that list is empty.
      const realIds = new Map();
      const realId = async (collection) => {
        if (!realIds.has(collection)) {
          let id = null;
          const r = await fetch(base + collection);
          if (r.ok) {
            const body = await r.json();
            const list = Object.values(body).find((v) => Array.isArray(v) && v.length > 0);
            if (list && Number.isInteger(list[0].id)) id = list[0].id;
          }
          realIds.set(collection, id);
        }
        return realIds.get(collection);
      };
      const fill = async (p) => {
        let out = p, real = true;
        for (let m; (m = /\{[^}]+\}/.exec(out));) {
          const id = await realId(out.slice(0, m.index - 1));
          if (id === null) real = false;
          out = out.slice(0, m.index) + String(id ?? 1) + out.slice(m.index + m[0].length);
        }
        return { url: out, real };
      };

      // The check bites: a path the server does not have is a 404.
      assert.equal((await fetch(`${base}/api/v1/no-such-route`)).status, 404, 'an unknown path is 404');

      for (const p of paths) {
        const documented = METHODS.filter((m) => doc.paths[p][m]);
        const { url, real } = await fill(p);
        await st.test(`${p} (${documented.join(', ')})`, async () => {
          // The methods: a PATCH (documented nowhere) is a 405 whose Allow lists the path's methods,
          // which must be the documented ones (HEAD comes with GET). A 404 would mean no route.
          assert.ok(!documented.includes('patch'), `${p}: the test uses PATCH as the undocumented method`);
          const r405 = await fetch(base + url, { method: 'PATCH' });
          await r405.arrayBuffer();
          assert.equal(r405.status, 405, `PATCH ${url}: expected 405 (a route without PATCH), got ${r405.status}`);
          const allow = (r405.headers.get('allow') || '').split(',').map((s) => s.trim().toLowerCase()).filter(Boolean);
          const expected = documented.includes('get') ? [...documented, 'head'] : documented;
          assert.deepEqual([...allow].sort(), [...expected].sort(),
            `${p}: the server allows ${allow.join(', ')}; the document lists ${documented.join(', ')}`);

          // GET answers where it is documented, with a documented status (200 on a real id).
          const r = await fetch(base + url);
          const text = await r.text();
          if (documented.includes('get')) {
            // The router's 404 says "no API endpoint"; a handler's 404 for an id that exists
            // nowhere (no IMU job yet, say) is a route answering, when the document lists it.
            assert.ok(!(r.status === 404 && /no API endpoint/.test(text)), `GET ${url} is documented but the server has no such route`);
            if (r.status === 404) assert.ok(!real, `GET ${url} (a real id) is 404`);
            const codes = Object.keys(doc.paths[p].get.responses || {});
            assert.ok(codes.includes(String(r.status)), `GET ${url} answered ${r.status}, documented: ${codes.join(', ')}`);
            if (real) assert.equal(r.status, 200, `GET ${url} (a real id)`);
          } else {
            assert.equal(r.status, 405, `GET ${url} is not documented but the server answered ${r.status}`);
          }
        });
      }
      assert.ok([...realIds.values()].some((id) => id !== null), 'at least one {id} was a real one');
      assert.ok(realIds.get('/api/v1/runs') !== null, 'a real run id from /api/v1/runs');
    });
  } finally {
    if (server) await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
