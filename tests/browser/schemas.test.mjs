// The JSON Schemas of docs/schemas checked against real outputs of the real binary (no browser):
// every schema compiles in Ajv's strict mode; every line of `uwbfuse simulate` recordings (every
// scenario), of the shared datasets' recordings and of `export-recording` after a real `serve` is
// a valid recording line; the live stream's messages (plain and ?batch=1, subscribe, error) match
// the ws-* schemas; the configuration examples of docs/configuration.md and docs/commissioning.md
// match config.schema.json / site.schema.json and the real reader (`serve --config`) takes them;
// SITE.json files written by `survey` and `calibrate-delays` match site.schema.json; and broken
// values fail, so the schemas bite.
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/schemas.test.mjs
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { DRAFT_2020_12, makeAjv, readSchemas, loadValidators, validateJsonl } from './schema_validators.mjs';
import { jsonBlocks, parseObjectOrMembers } from './doc_json_blocks.mjs';
import { openStream } from './stream_client.mjs';

const sharedDatasets = path.resolve(repoRoot, '..', 'shared', 'datasets');
const SCENARIO_SECONDS = 20;   // --duration of the non-paper scenarios: short, to stay fast
const WANT_FIXES = 30;         // fix messages to collect per stream mode

let bin, tmp, v;
let server, db;   // the real serve of the stream and export tests
// Real values kept for the negative checks (f).
const samples = {};

before(() => {
  bin = serverBinary();
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-schemas-'));
  v = loadValidators();
});
after(async () => {
  if (server) await stopServer(server);   // left running only when a stream test failed
  if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

const run = (args, opts = {}) => execFileSync(bin, args, { cwd: repoRoot, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], ...opts });

function assertLinesValid(file, what) {
  const r = validateJsonl(v, 'recording-line', file);
  assert.ok(r.lines > 0, `${what}: ${file} has lines to validate`);
  assert.deepEqual(r.failures, [], `${what}: every line of ${file} is a valid recording line (recording-line.schema.json)`);
  return r;
}

const addCounts = (into, byType) => { for (const [k, n] of Object.entries(byType)) into[k] = (into[k] ?? 0) + n; };

// ---- (a) ----
test('schemas: every file of docs/schemas compiles with Ajv2020 in strict mode and has $id, title and description', () => {
  const all = readSchemas();
  const names = all.map((s) => s.file.replace(/\.schema\.json$/, ''));
  for (const name of ['ws-fix', 'ws-batch', 'ws-subscribed', 'ws-error', 'ws-subscribe', 'ws-message', 'recording-line',
    'recording-anchor', 'recording-range', 'recording-imu', 'recording-truth', 'recording-anchor-range', 'config', 'site'])
    assert.ok(names.includes(name), `docs/schemas holds ${name}.schema.json`);
  const ajv = makeAjv();
  for (const { file, schema } of all) {
    assert.equal(schema.$schema, DRAFT_2020_12, `${file}: $schema is draft 2020-12`);
    assert.ok(typeof schema.$id === 'string' && schema.$id.endsWith(`/${file}`), `${file}: $id ends with its file name (${schema.$id})`);
    assert.ok(schema.title && schema.description, `${file}: has a title and a description`);
    ajv.addSchema(schema);
  }
  for (const { file, schema } of all) {
    assert.doesNotThrow(() => ajv.getSchema(schema.$id), `${file}: compiles in strict mode`);
  }
  // config.schema.json: each object of the file is a $defs entry named with its reader path, with
  // explicit properties (the one map keyed by ids excepted), for the C++ field-list comparison.
  const config = all.find((s) => s.file === 'config.schema.json').schema;
  for (const [name, def] of Object.entries(config.$defs)) {
    if (def.type !== 'object') continue;
    assert.match(def.description, /^Path `\.[^`]*`/, `config.schema.json $defs/${name}: description starts with its reader path`);
    if (name === 'survey') continue;   // any content: the reader checks only that it is an object
    if (def.patternProperties) {
      assert.equal(name, 'device_delays', `config.schema.json $defs/${name}: patternProperties only for the map keyed by device ids`);
    } else {
      assert.ok(def.properties && def.additionalProperties === false, `config.schema.json $defs/${name}: explicit properties, no others`);
    }
  }
});

// ---- (b) ----
test('recordings: every line `uwbfuse simulate` writes, for every scenario, is a valid recording line', (t) => {
  const help = run(['simulate', '--help']);
  const scenarios = [...new Set([...help.matchAll(/--scenario ([a-z0-9|-]+)/g)].flatMap((m) => m[1].split('|')))];
  assert.ok(scenarios.includes('paper') && scenarios.length > 1, `simulate --help names the paper scenario and others (${scenarios})`);
  const total = {};
  let lines = 0;
  for (const scenario of scenarios) {
    const out = path.join(tmp, `sim-${scenario}.jsonl`);
    const args = scenario === 'paper'
      ? ['simulate', '--scenario', 'paper', '--seed', '1', '--out', out]
      : ['simulate', '--scenario', scenario, '--seed', '1', '--duration', String(SCENARIO_SECONDS), '--anchor-ranges', 'on', '--out', out];
    run(args);
    const r = assertLinesValid(out, `simulate --scenario ${scenario}`);
    lines += r.lines;
    addCounts(total, r.byType);
    samples.rangeLine ??= fs.readFileSync(out, 'utf8').split('\n').find((l) => l.includes('"type":"range"'));
  }
  for (const type of ['anchor', 'range', 'imu', 'truth', 'anchor_range'])
    assert.ok(total[type] > 0, `the simulated recordings hold ${type} lines, so that schema was exercised (${JSON.stringify(total)})`);
  t.diagnostic(`simulate: ${lines} lines of ${scenarios.length} scenarios validated ${JSON.stringify(total)}`);
});

test('recordings: every line of the shared datasets\' recordings (synthetic-3d, Hanyang converted) is a valid recording line', (t) => {
  if (!fs.existsSync(sharedDatasets)) {
    t.skip(`${sharedDatasets} is absent (a fresh clone may not have it): shared recordings not validated`);
    return;
  }
  const files = fs.readdirSync(path.join(sharedDatasets, 'synthetic-3d')).filter((f) => f.endsWith('.jsonl'));
  assert.ok(files.length > 0, 'synthetic-3d holds JSONL recordings');
  let lines = 0;
  for (const f of files) lines += assertLinesValid(path.join(sharedDatasets, 'synthetic-3d', f), `synthetic-3d/${f}`).lines;
  t.diagnostic(`synthetic-3d: ${lines} lines of ${files.length} recordings validated`);
  // The Hanyang dataset is CSV: its converter (tools/hanyang-to-jsonl.py) makes the recording.
  const caseDir = path.join(sharedDatasets, 'hanyang-outdoor', 'Dynamic_measurements', 'LOS', 'Trajectory_A', 'Case_1');
  const out = path.join(tmp, 'hanyang-case1.jsonl');
  const conv = spawnSync('python3', [path.join(repoRoot, 'tools', 'hanyang-to-jsonl.py'), caseDir, out], { encoding: 'utf8' });
  if (conv.error) {
    t.diagnostic(`python3 not available (${conv.error.code}): the Hanyang conversion is not validated`);
    return;
  }
  assert.equal(conv.status, 0, `tools/hanyang-to-jsonl.py converts ${caseDir}: ${conv.stderr}`);
  const r = assertLinesValid(out, 'hanyang-to-jsonl.py Case_1');
  t.diagnostic(`Hanyang Case_1 (converted): ${r.lines} lines validated ${JSON.stringify(r.byType)}`);
});

// ---- (c) and (d): one real serve ----
// The (tag, source) pairs the server has fixes of (GET /api/v1/tags), once it has some of both sources.
async function tagSourcePairs(port, timeoutMs = 10000) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const { tags } = await (await fetch(`http://127.0.0.1:${port}/api/v1/tags`)).json();
    const pairs = tags.flatMap((t) => Object.keys(t.last).map((source) => `${t.tag}/${source}`));
    if (pairs.some((p) => p.endsWith('/uwb')) && pairs.some((p) => p.endsWith('/fused'))) return pairs;
    if (Date.now() > end) throw new Error(`no uwb and fused fixes in GET /api/v1/tags within ${timeoutMs} ms: ${JSON.stringify(tags)}`);
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
}

test('stream: plain mode — snapshot and fixes, subscribe/subscribed, a bad subscribe and its error, ping/pong, close 1000', async (t) => {
  db = path.join(tmp, 'serve.db');
  server = await startServer({ bin, db, speed: 20 });
  const known = await tagSourcePairs(server.port);
  const s = openStream(`ws://127.0.0.1:${server.port}/api/v1/stream`);
  await s.opened;
  const fixes = [];
  while (fixes.length < WANT_FIXES) fixes.push((await s.next((m) => m.type === 'fix', `fix message ${fixes.length + 1}`)).json);
  // The snapshot comes first: the latest fix of each tag and source, one each.
  const snapshot = fixes.slice(0, known.length).map((f) => `${f.tag}/${f.source}`);
  assert.equal(new Set(snapshot).size, known.length, `the first ${known.length} messages are the snapshot, one per tag and source (${snapshot})`);
  samples.fix = fixes[0];

  const tag = fixes[0].tag;
  const subscribe = { type: 'subscribe', tags: [tag, tag], sources: ['fused'] };
  assert.equal(v.errorsOf('ws-subscribe', subscribe), null, 'the subscribe message sent is valid for ws-subscribe.schema.json');
  s.ws.send(JSON.stringify(subscribe));
  const subscribed = (await s.next((m) => m.type === 'subscribed', 'subscribed message')).json;
  assert.deepEqual(subscribed.tags, [tag], 'subscribed lists the tag once (duplicates removed)');
  assert.deepEqual(subscribed.sources, subscribe.sources, 'subscribed lists the sources sent');
  const narrowed = (await s.next((m) => m.type === 'fix' && m.source === 'fused', 'fix after the subscription')).json;
  assert.equal(narrowed.tag, tag, 'a fix after the subscription is of the subscribed tag');

  const bad = { type: 'subscribe', sources: ['gps'] };
  assert.notEqual(v.errorsOf('ws-subscribe', bad), null, 'ws-subscribe.schema.json refuses a source other than uwb/fused');
  s.ws.send(JSON.stringify(bad));
  const error = (await s.next((m) => m.type === 'error', 'error message for a bad subscribe')).json;
  assert.match(error.error.message, /sources/, 'the error message names the field (sources)');
  const unknownField = { type: 'subscribe', tags: [tag], colour: 'red' };
  assert.notEqual(v.errorsOf('ws-subscribe', unknownField), null, 'ws-subscribe.schema.json refuses an unknown field');
  s.ws.send(JSON.stringify(unknownField));
  await s.next((m) => m.type === 'error', 'error message for a subscribe with an unknown field');

  const payload = Buffer.from(`schemas-${process.pid}`);
  const pong = new Promise((resolve) => s.ws.once('pong', resolve));
  s.ws.ping(payload);
  const echoed = await Promise.race([pong, new Promise((_, reject) => setTimeout(() => reject(new Error('no pong within 5 s')), 5000))]);
  assert.deepEqual(echoed, payload, 'the pong carries the ping\'s payload');

  s.ws.close(1000, 'done');
  const closed = await s.closing;
  assert.equal(closed.code, 1000, 'the server echoes close code 1000');

  let nFix = 0;
  for (const m of s.received) {
    assert.equal(m.isBinary, false, 'stream messages are text frames');
    assert.ok(!Array.isArray(m.json), 'plain mode: no arrays');
    assert.equal(v.errorsOf('ws-message', m.json), null, `plain mode: ws-message.schema.json accepts ${m.text.slice(0, 200)}`);
    const name = { fix: 'ws-fix', subscribed: 'ws-subscribed', error: 'ws-error' }[m.json.type];
    assert.ok(name, `plain mode: a known message type (${m.json.type})`);
    assert.equal(v.errorsOf(name, m.json), null, `plain mode: ${name}.schema.json accepts ${m.text.slice(0, 200)}`);
    if (name === 'ws-fix') nFix += 1;
  }
  t.diagnostic(`plain stream: ${s.received.length} messages validated (${nFix} fixes, the rest subscribed/error)`);
});

test('stream: batch mode (?batch=1) — arrays of fix messages match ws-batch, protocol messages stay objects', async (t) => {
  assert.ok(server, 'the server of the plain-mode test is running');
  const s = openStream(`ws://127.0.0.1:${server.port}/api/v1/stream?batch=1`);
  await s.opened;
  let fixes = 0;
  while (fixes < WANT_FIXES) fixes += (await s.next((m) => Array.isArray(m), `batch array (after ${fixes} fixes)`)).json.length;
  s.ws.send(JSON.stringify({ type: 'subscribe', sources: ['uwb'] }));
  const subscribed = await s.next((m) => !Array.isArray(m) && m.type === 'subscribed', 'subscribed message in batch mode');
  assert.equal(v.errorsOf('ws-subscribed', subscribed.json), null, 'batch mode: subscribed is a plain object matching ws-subscribed');
  s.ws.close(1000);
  assert.equal((await s.closing).code, 1000, 'batch mode: the server echoes close code 1000');
  let arrays = 0, inArrays = 0;
  for (const m of s.received) {
    assert.equal(v.errorsOf('ws-message', m.json), null, `batch mode: ws-message.schema.json accepts ${m.text.slice(0, 200)}`);
    if (Array.isArray(m.json)) {
      assert.equal(v.errorsOf('ws-batch', m.json), null, `batch mode: ws-batch.schema.json accepts ${m.text.slice(0, 200)}`);
      arrays += 1;
      inArrays += m.json.length;
      samples.batch ??= m.json;
    }
  }
  t.diagnostic(`batch stream: ${s.received.length} messages validated (${arrays} arrays holding ${inArrays} fixes)`);
});

test('recordings: every line `export-recording` writes after a real serve is a valid recording line', async (t) => {
  assert.ok(server, 'the server of the stream tests is running');
  const stopped = await stopServer(server);
  assert.ok(!stopped.timedOut, 'serve stops on SIGTERM');
  server = null;
  const out = path.join(tmp, 'export.jsonl');
  run(['export-recording', '--db', db, '--out', out]);
  const r = assertLinesValid(out, 'export-recording');
  t.diagnostic(`export-recording: ${r.lines} lines validated ${JSON.stringify(r.byType)}`);
});

// ---- (e) ----
// Which ```json blocks of the two docs are configuration files, by the heading they stand under.
// A new block under another heading fails the test until it is classified here.
const DOC_BLOCKS = {
  'configuration.md': {
    'Network limits, access and logs (`serve` flags)': 'config',   // members of a file
    'The configuration file (JSON)': 'config',
    'The effective estimator configuration': null,                 // the estimator object replay prints
    '`/api/v1/health` with live sources': null,                    // a health answer
  },
  'commissioning.md': {
    'The output file': 'site',                                      // SITE.json of `uwbfuse survey`
    'Moved-anchor alarm': null,                                     // a health fragment
  },
};

// Files a configuration names (noise, calibration) made for real so serve can start: noise files
// by `uwbfuse allan` on white noise, calibration files as the identity calibration (imu_tk layout:
// T, K, then B).
function provideReferencedFiles(config, dir) {
  const place = (p) => { const f = path.resolve(dir, p); fs.mkdirSync(path.dirname(f), { recursive: true }); return f; };
  let seed = 12345;
  const noise = () => { seed = (seed * 1103515245 + 12345) % 2147483648; return seed / 2147483648 - 0.5; };
  for (const n of [config.noise ?? []].flat()) {
    const rates = path.join(dir, 'white-noise.txt');
    fs.writeFileSync(rates, Array.from({ length: 4000 }, () => `${noise() * 0.01} ${noise() * 0.01} ${noise() * 0.01}`).join('\n') + '\n');
    run(['allan', '--in', rates, '--rate', '100', '--sensor', /acc/.test(n) ? 'accel' : 'gyro',
      '--out-csv', path.join(dir, 'allan.csv'), '--out-json', place(n)]);
  }
  const identity = '1 0 0\n0 1 0\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n0\n0\n0\n';
  for (const s of config.sources ?? []) {
    if (typeof s.calibration === 'string') {
      for (const f of ['acc.calib', 'gyro.calib']) fs.writeFileSync(place(path.join(s.calibration, f)), identity);
    } else if (s.calibration) {
      for (const f of [s.calibration.acc, s.calibration.gyro]) fs.writeFileSync(place(f), identity);
    }
  }
}

test('docs: every configuration example of configuration.md and commissioning.md matches its schema and the real reader takes it', async (t) => {
  let n = 0;
  for (const [doc, headings] of Object.entries(DOC_BLOCKS)) {
    for (const block of jsonBlocks(path.join(repoRoot, 'docs', doc))) {
      const where = `docs/${doc}:${block.line} ("${block.heading}")`;
      assert.ok(block.heading in headings, `${where}: a json block under a heading this test classifies (add it to DOC_BLOCKS)`);
      const kind = headings[block.heading];
      if (!kind) continue;
      let config;
      assert.doesNotThrow(() => { config = parseObjectOrMembers(block.text); }, `${where}: the example is JSON (an object or its members)`);
      const schema = kind === 'site' ? 'site' : 'config';
      assert.equal(v.errorsOf(schema, config), null, `${where}: ${schema}.schema.json accepts the example`);
      if (kind === 'site') assert.equal(v.errorsOf('config', config), null, `${where}: config.schema.json accepts the SITE.json example`);

      const dir = path.join(tmp, `example-${doc}-${block.line}`);
      fs.mkdirSync(dir, { recursive: true });
      const file = path.join(dir, 'site.json');
      fs.writeFileSync(file, JSON.stringify(config, null, 2));
      provideReferencedFiles(config, dir);
      let started;
      try {
        started = await startServer({ bin, db: path.join(dir, 'uwbfuse.db'), sim: false, extraArgs: ['--config', file] });
      } catch (e) {
        assert.fail(`${where}: serve --config takes the example: ${e.message}`);
      }
      await stopServer(started);
      n += 1;
    }
  }
  assert.ok(n >= 3, `the docs hold configuration examples to check (${n})`);
  t.diagnostic(`docs: ${n} configuration examples validated and loaded by serve --config`);
});

test('site files: SITE.json written by `uwbfuse survey` and `uwbfuse calibrate-delays` matches site.schema.json', (t) => {
  const written = [];
  for (const scenario of ['ceiling-cart', 'drone']) {
    const rec = path.join(tmp, `site-${scenario}.jsonl`);
    run(['simulate', '--scenario', scenario, '--seed', '2', '--duration', String(SCENARIO_SECONDS), '--anchor-ranges', 'on', '--out', rec]);
    const site = path.join(tmp, `site-${scenario}.json`);
    const survey = spawnSync(bin, ['survey', '--in', rec, '--out', site], { encoding: 'utf8' });
    assert.equal(survey.status, 0, `survey of simulate --scenario ${scenario} writes a SITE.json: ${survey.stdout}${survey.stderr}`);
    written.push(site);
    const delays = path.join(tmp, `site-${scenario}-delays.json`);
    const cal = spawnSync(bin, ['calibrate-delays', '--in', rec, '--config', site, '--out', delays], { encoding: 'utf8' });
    assert.equal(cal.status, 0, `calibrate-delays over the ${scenario} survey writes a SITE.json: ${cal.stdout}${cal.stderr}`);
    written.push(delays);
  }
  const capture = path.join(sharedDatasets, 'trek1000-capture', 'anchor0_capture.txt');
  if (fs.existsSync(capture)) {
    const kit = path.join(tmp, 'site-trek1000.json');
    run(['survey', '--in', `trek1000@file:${capture}`, '--out', kit, '--height', 'A0=0', '--height', 'A1=0', '--height', 'A2=0']);
    written.push(kit);
  } else {
    t.diagnostic(`${capture} is absent: the TREK1000 capture's survey is not validated`);
  }
  for (const f of written) {
    const site = JSON.parse(fs.readFileSync(f, 'utf8'));
    assert.equal(v.errorsOf('site', site), null, `site.schema.json accepts ${path.basename(f)}`);
    samples.site ??= site;
  }
  assert.ok(written.some((f) => JSON.parse(fs.readFileSync(f, 'utf8')).antenna_delays), 'a validated SITE.json holds antenna_delays');
  t.diagnostic(`site files: ${written.length} SITE.json files validated`);
});

// ---- (f) ----
test('negative: broken values fail their schemas (and the reader refuses an unknown configuration field)', async () => {
  assert.ok(samples.fix && samples.rangeLine && samples.batch && samples.site, 'real samples were kept by the tests above');
  const fix = { ...samples.fix, x: String(samples.fix.x) };
  assert.notEqual(v.errorsOf('ws-fix', fix), null, 'ws-fix.schema.json refuses a fix whose x is a string');
  assert.notEqual(v.errorsOf('ws-message', fix), null, 'ws-message.schema.json refuses a fix whose x is a string');
  assert.notEqual(v.errorsOf('ws-fix', { ...samples.fix, id: 1 }), null, 'ws-fix.schema.json refuses a field the server never sends (id)');
  const { quality, ...noQuality } = samples.fix;
  assert.ok(quality, 'the real fix has a quality');
  assert.notEqual(v.errorsOf('ws-fix', noQuality), null, 'ws-fix.schema.json refuses a fix without quality');
  assert.notEqual(v.errorsOf('ws-batch', []), null, 'ws-batch.schema.json refuses an empty array');
  assert.notEqual(v.errorsOf('ws-batch', [...samples.batch, fix]), null, 'ws-batch.schema.json refuses an array holding a broken fix');

  const { d, ...noD } = JSON.parse(samples.rangeLine);
  assert.equal(typeof d, 'number', 'the real range line has d');
  assert.notEqual(v.errorsOf('recording-range', noD), null, 'recording-range.schema.json refuses a range line without d');
  assert.notEqual(v.errorsOf('recording-line', noD), null, 'recording-line.schema.json refuses a range line without d');
  assert.notEqual(v.errorsOf('recording-line', { ...noD, d: null }), null, 'recording-line.schema.json refuses a null d');

  const config = { version: 1, colour: 'red' };
  assert.notEqual(v.errorsOf('config', config), null, 'config.schema.json refuses an unknown top-level field');
  assert.notEqual(v.errorsOf('config', { sources: [{ parser: 'trek1000', transport: 'stdin', baud: 9600 }] }), null,
    'config.schema.json refuses an unknown field of .sources[]');
  assert.notEqual(v.errorsOf('config', { http: { max_header_bytes: 10 } }), null, 'config.schema.json refuses http.max_header_bytes below 1024');
  assert.notEqual(v.errorsOf('site', { ...samples.site, survey: { ...samples.site.survey, colour: 'red' } }), null,
    'site.schema.json refuses an unknown field of the survey record');
  const file = path.join(tmp, 'unknown-field.json');
  fs.writeFileSync(file, JSON.stringify(config));
  const serve = spawnSync(bin, ['serve', '--config', file, '--listen', '127.0.0.1:0', '--db', path.join(tmp, 'unknown.db')],
    { encoding: 'utf8', timeout: 10000 });
  assert.equal(serve.status, 2, `serve --config refuses the unknown top-level field with status 2: ${serve.stdout}${serve.stderr}`);
  assert.match(serve.stdout + serve.stderr, /colour/, 'serve names the unknown field');
});
