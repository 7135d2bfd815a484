// Browser test of "the current run" on the dashboard against two real `uwbfuse serve`s on one
// database (as instances share a PostgreSQL): the second server's run is the newest stored, yet
// the first server's page names, scores and acts on the first's own run (health's `run`) in the
// header, Position error, *Mark arrival* and *Stop current run*; the second's run is untouched.
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/current_run.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

test('dashboard: the header, the statistics and the admin actions use this server\'s run, not the newest stored', { timeout: 180000 }, async () => {
  const bin = serverBinary();
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-current-run-'));
  const db = path.join(tmp, 'shared.db');
  let first = null, second = null, browser = null;
  const pageErrors = [];
  try {
    // Slow enough that both runs are still going while the page acts.
    first = await startServer({ bin, db, speed: 1 });
    second = await startServer({ bin, db, speed: 1 });
    const base = `http://127.0.0.1:${first.port}/`;
    const get = async (p) => (await fetch(`${base}api/v1/${p}`)).json();
    const secondHealth = await (await fetch(`http://127.0.0.1:${second.port}/api/v1/health`)).json();
    assert.equal(secondHealth.run.id, 2, 'the second server writes to run 2, the newest stored');
    assert.equal((await get('health')).run.id, 1, 'the first server writes to run 1');

    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
    const page = await (await browser.newContext({ viewport: { width: 1366, height: 900 } })).newPage();
    page.setDefaultTimeout(20000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    const statsRuns = [];
    page.on('request', (r) => { if (r.url().includes('/api/v1/stats')) statsRuns.push(new URL(r.url()).searchParams.get('run')); });
    await page.goto(base, { waitUntil: 'load' });

    await page.waitForFunction(() => / \(run 1\)$/.test(document.getElementById('run-name').textContent));
    await page.waitForFunction(() => document.getElementById('stats-run').textContent === 'run 1');
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live');
    assert.ok(!statsRuns.includes('2'), `the statistics were never asked for run 2: ${statsRuns}`);
    assert.ok(statsRuns.includes('1'), `the statistics are asked for health's run: ${statsRuns}`);

    const token = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
      .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
    await page.fill('#admin-token', token);
    await page.click('#token-form button[type="submit"]');
    const ok = async (button) => {
      await page.evaluate(() => { document.getElementById('admin-status').dataset.ok = ''; });
      await page.click(button);
      await page.waitForFunction(() => document.getElementById('admin-status').dataset.ok !== '');
      const s = await page.evaluate(() => { const e = document.getElementById('admin-status'); return { text: e.textContent, ok: e.dataset.ok }; });
      assert.equal(s.ok, 'true', `${button}: ${s.text}`);
      return s.text;
    };
    await page.fill('#arrival-tag', 'T0');
    await page.selectOption('#arrival-point', '2');
    assert.match(await ok('#arrival-mark'), /T0 at point 2 in run 1, now$/);
    assert.equal((await get('runs/1/arrivals')).arrivals.length, 1);
    assert.equal((await get('runs/2/arrivals')).arrivals.length, 0);
    assert.match(await ok('#run-stop'), /Stop run 1.*stopped at/);
    const runs = (await get('runs')).runs;
    assert.notEqual(runs.find((r) => r.id === 1).stopped_ts, null, 'this server\'s run is stopped');
    assert.equal(runs.find((r) => r.id === 2).stopped_ts, null, 'the other server\'s run still goes');
    assert.deepEqual(pageErrors, []);
  } finally {
    if (browser) await browser.close();
    if (first) await stopServer(first);
    if (second) await stopServer(second);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
