// The client examples of docs/clients.md, run as printed against a real `serve --require-read-token`
// (the simulator at speed 2, so fixes keep coming): every block marked `<!-- example: NAME -->` is
// written to a temp dir and run, the Python ones with python3, the Node ones with node (`ws` found
// through a node_modules link to tests/browser's), the browser one in headless Chromium (Debian's)
// on a page of the server's own origin. The base URL is their first argument and the read token
// comes from UWBFUSE_TOKEN, as the document says.
//
// History: a run is frozen (run 2 started over REST), then each history example's printed fixes
// must be exactly the run's (ids in order, count in the last line), also with --source fused.
// Live: each live example prints its --count fixes with tag, source, t, x, y, z and units, narrowed
// by --tags/--sources (with --batch), then closes cleanly (1000) and exits 0. Without the token
// the examples fail and say 401.
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/clients_doc.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFile, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

const EXAMPLES = ['history.py', 'live.py', 'history.mjs', 'live.mjs', 'browser.js'];
const HISTORY_LINE = /^id=(\d+) run=(\d+) (\S+) (uwb|fused) t=-?\d+\.\d{3} s x=-?\d+\.\d{3} m y=-?\d+\.\d{3} m z=-?\d+\.\d{3} m (ok|degraded|reinit)$/;
const LIVE_LINE = /^(\S+) (uwb|fused) t=-?\d+\.\d{3} s x=-?\d+\.\d{3} m y=-?\d+\.\d{3} m z=-?\d+\.\d{3} m (ok|degraded|reinit)$/;
const BROWSER_LINE = /^(\S+) (uwb|fused) x=-?\d+\.\d{3} m y=-?\d+\.\d{3} m$/;

// Every marked block: {name: code}. A marker must be followed by a fenced block.
function examples(markdown) {
  const out = {};
  const re = /^<!-- example: (\S+) -->\n```[a-z]*\n([\s\S]*?)\n```/gm;
  for (let m; (m = re.exec(markdown));) out[m[1]] = m[2] + '\n';
  const markers = (markdown.match(/^<!-- example: /gm) || []).length;
  assert.equal(Object.keys(out).length, markers, 'every example marker is followed by a fenced code block');
  return out;
}

// Runs a program to its end: {code, stdout, stderr, lines}; never throws on a nonzero status.
function run(cmd, args, { env = {}, cwd, timeoutMs = 30000 } = {}) {
  return new Promise((resolve) => {
    execFile(cmd, args, { cwd, env: { ...process.env, UWBFUSE_TOKEN: '', ...env }, timeout: timeoutMs, maxBuffer: 64 << 20 },
      (err, stdout, stderr) => {
        const code = err ? (err.code ?? err.signal) : 0;
        resolve({ code, stdout, stderr, lines: stdout.split('\n').filter(Boolean), what: `${path.basename(args[0])} ${args.slice(1).join(' ')}` });
      });
  });
}

const explain = (r) => `${r.what}: exit ${r.code}\nstdout (end): ${r.stdout.slice(-1500)}\nstderr: ${r.stderr.slice(-1500)}`;

test('the examples of docs/clients.md work against a real serve', { timeout: 180000 }, async (t) => {
  const code = examples(fs.readFileSync(path.join(repoRoot, 'docs/clients.md'), 'utf8'));
  for (const name of EXAMPLES) assert.ok(code[name], `docs/clients.md has the example ${name}`);

  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-clients-'));
  const dir = path.join(tmp, 'examples');
  fs.mkdirSync(dir);
  for (const [name, text] of Object.entries(code)) fs.writeFileSync(path.join(dir, name), text);
  // `import WebSocket from 'ws'` resolves from the script's directory upwards (ES modules ignore NODE_PATH).
  fs.symlinkSync(path.join(repoRoot, 'tests/browser/node_modules'), path.join(dir, 'node_modules'), 'dir');
  const db = path.join(tmp, 'c.db');
  let server = null, browser = null;
  try {
    // Speed 2: the simulated run (172 s) lasts 86 s, longer than this test, so fixes keep coming.
    server = await startServer({ bin, db, speed: 2, extraArgs: ['--require-read-token'] });
    const base = `http://127.0.0.1:${server.port}`;
    const createToken = (role) => execFileSync(bin, ['token', 'create', '--role', role, '--db', db],
      { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] }).toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
    const readToken = createToken('read'), adminToken = createToken('admin');
    const api = async (p, init = {}) => {
      const res = await fetch(base + p, { ...init, headers: { Authorization: `Bearer ${adminToken}`, ...(init.headers || {}) } });
      const body = await res.json();
      assert.ok(res.ok, `${init.method || 'GET'} ${p}: ${res.status} ${JSON.stringify(body)}`);
      return body;
    };
    const restFixes = async (query) => (await api(`/api/v1/fixes?${query}&limit=10000`)).fixes;
    const withToken = { env: { UWBFUSE_TOKEN: readToken } };
    const py = (name, args, opts = withToken) => run('python3', [path.join(dir, name), base, ...args], opts);
    const node = (name, args, opts = withToken) => run(process.execPath, [path.join(dir, name), base, ...args], { ...opts, cwd: dir });

    // Run 1 gets some fixes, then is frozen: run 2 takes the fixes that follow.
    const deadline = Date.now() + 20000;
    while ((await restFixes('run=1')).length < 100 && Date.now() < deadline) await new Promise((r) => setTimeout(r, 200));
    const run2 = await api('/api/v1/runs', { method: 'POST', body: JSON.stringify({ name: 'clients doc' }), headers: { 'Content-Type': 'application/json' } });
    assert.equal(run2.id, 2, 'run 2 started');
    // Until run 1's queued fixes are written: its count the same twice, half a second apart
    // (the store commits a batch at least every few hundred ms while fixes flow).
    let run1 = await restFixes('run=1'), before = -1;
    for (let i = 0; i < 40 && run1.length !== before; i++) {
      before = run1.length;
      await new Promise((r) => setTimeout(r, 500));
      run1 = await restFixes('run=1');
    }
    assert.ok(run1.length >= 100, `run 1 holds ${run1.length} fixes`);
    assert.equal((await api('/api/v1/runs/1')).stopped_ts !== null, true, 'run 1 is stopped');

    const checkHistory = (r, want) => {
      assert.equal(r.code, 0, explain(r));
      const last = r.lines.at(-1);
      assert.match(last, /^\d+ fixes in \d+ page\(s\)$/, explain(r));
      const printed = r.lines.slice(0, -1).map((l) => {
        const m = HISTORY_LINE.exec(l);
        assert.ok(m, `${r.what}: a fix line with units: ${l}`);
        return { id: Number(m[1]), run: Number(m[2]), tag: m[3], source: m[4] };
      });
      assert.equal(Number(last.split(' ')[0]), want.length, `${r.what} says ${last}; REST has ${want.length}`);
      assert.deepEqual(printed.map((f) => f.id), want.map((f) => f.id), `${r.what}: the printed fixes are the REST ones`);
      assert.deepEqual(printed.map((f) => `${f.run} ${f.tag} ${f.source}`), want.map((f) => `${f.run} ${f.tag} ${f.source}`));
      return Number(/in (\d+) page/.exec(last)[1]);
    };
    const checkLive = (r, count, { tag, source } = {}) => {
      assert.equal(r.code, 0, explain(r));
      assert.equal(r.lines.at(-1), 'closed: 1000', `${r.what} closes cleanly\n${explain(r)}`);
      const fixes = r.lines.slice(0, -1);
      assert.equal(fixes.length, count, `${r.what} prints --count ${count} fixes\n${explain(r)}`);
      for (const l of fixes) {
        const m = LIVE_LINE.exec(l);
        assert.ok(m, `${r.what}: a fix line with tag, source, t, x, y, z and units: ${l}`);
        if (tag) assert.equal(m[1], tag, `${r.what}: only tag ${tag}: ${l}`);
        if (source) assert.equal(m[2], source, `${r.what}: only ${source} fixes: ${l}`);
      }
      return fixes;
    };

    for (const [name, runner] of [['history.py', py], ['history.mjs', node]]) {
      await t.test(`${name}: the run's fixes, page by page`, async () => {
        // Pages of 40: several, so the cursor is followed.
        const pages = checkHistory(await runner(name, ['--run', '1', '--limit', '40']), run1);
        assert.ok(pages >= 3, `${name} read ${run1.length} fixes in ${pages} pages of 40`);
        checkHistory(await runner(name, ['--run', '1', '--source', 'fused']), run1.filter((f) => f.source === 'fused'));
      });
      await t.test(`${name}: without the read token, a 401 in words`, async () => {
        const r = await runner(name, ['--run', '1'], {});
        assert.notEqual(r.code, 0, explain(r));
        assert.match(r.stderr, /401 .*needs a token with role read/, explain(r));
      });
    }

    for (const [name, runner] of [['live.py', py], ['live.mjs', node]]) {
      await t.test(`${name}: live fixes, then a clean close`, async () => {
        checkLive(await runner(name, ['--count', '5']), 5);
        checkLive(await runner(name, ['--count', '4', '--tags', 'T0', '--sources', 'fused', '--batch']), 4, { tag: 'T0', source: 'fused' });
      });
      await t.test(`${name}: without the read token, or with a bad subscription, it says why`, async () => {
        let r = await runner(name, ['--count', '2'], {});
        assert.notEqual(r.code, 0, explain(r));
        assert.match(r.stderr, /401/, explain(r));
        r = await runner(name, ['--count', '2', '--sources', 'imu']);
        assert.notEqual(r.code, 0, explain(r));
        assert.match(r.stderr, /400.*sources/, explain(r));
      });
    }

    await t.test('browser.js: native WebSocket in Chromium, token in the query', async () => {
      const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
      assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
      browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
      const open = async (token) => {
        // A page of the server's own origin (a static file: no dashboard script of its own runs);
        // the server's Content-Security-Policy forbids inline scripts, which is how the test injects it.
        const context = await browser.newContext({ bypassCSP: true });
        const page = await context.newPage();
        const lines = [];
        page.on('console', (msg) => lines.push(msg.text()));
        await page.goto(`${base}/style.css`);
        if (token) await page.evaluate((tk) => sessionStorage.setItem('token', tk), token);
        await page.addScriptTag({ content: code['browser.js'] });
        return { page, lines };
      };
      const waitFor = async (pred, what, lines, ms = 15000) => {
        const end = Date.now() + ms;
        while (!pred() && Date.now() < end) await new Promise((r) => setTimeout(r, 100));
        assert.ok(pred(), `${what}; console: ${lines.slice(-10).join(' | ')}`);
      };

      const { page, lines } = await open(readToken);
      const fixLines = () => lines.filter((l) => BROWSER_LINE.test(l));
      await waitFor(() => fixLines().length >= 3, 'the page prints at least 3 fixes', lines);
      for (const l of fixLines()) assert.equal(BROWSER_LINE.exec(l)[2], 'fused', `sources=fused: ${l}`);
      await page.evaluate(() => stream.close(1000)); // eslint-disable-line no-undef
      await waitFor(() => lines.some((l) => /^stream closed: 1000\b/.test(l)), 'a clean close is reported', lines);
      await page.context().close();

      const refused = await open(null);
      await waitFor(() => refused.lines.some((l) => /^stream closed: 1006\b/.test(l)), 'without a token the stream does not open', refused.lines);
      assert.equal(refused.lines.filter((l) => BROWSER_LINE.test(l)).length, 0, 'no fixes without a token');
      await refused.page.context().close();
    });
  } finally {
    if (browser) await browser.close();
    if (server) await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
