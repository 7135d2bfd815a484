// Browser test of the antenna-delay wizard (docs/dashboard.md, "Calibrate antenna delays"): the
// real server reads a recording (tests/integration/delayed_recording.py) of tag T0 standing on P1
// with a 25 cm antenna delay (the anchors' delays configured), paced in real time as a
// `jsonl@file:` source. Without a token the
// wizard's Start is refused and says to enter an admin token; with an admin token typed into the
// Administration panel: Start, the progress in seconds and ranges, the result (T0's delay in cm
// and ticks +- sigma, a residual per anchor in cm, the verdict in words), Apply, and the delays in
// force show T0's delay as stored; the server reports the same delay in force in its health.
//
// Run from the repo root: npm ci --prefix tests/browser && node --test tests/browser/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

const TAG_DELAY = 0.25;  // m
const TICK_M = 0.0046917;

test('the antenna-delay wizard', { timeout: 120000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-delays-'));
  const rec = path.join(tmp, 'rec.jsonl');
  const site = path.join(tmp, 'site.json');
  execFileSync('python3', [path.join(repoRoot, 'tests/integration/delayed_recording.py'), rec, site, '--static', '--anchor-delays',
    '--duration', '300', '--tag-delay', String(TAG_DELAY), '--source', `file:${rec}?pace=device`], { stdio: ['ignore', 'pipe', 'pipe'] });
  const db = path.join(tmp, 'u.db');
  const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { encoding: 'utf8' }).trim().split('\n').pop().trim();
  const server = await startServer({ bin, db, sim: false, extraArgs: ['--config', site] });
  const base = `http://127.0.0.1:${server.port}`;
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const pageErrors = [];
  const open = async () => {
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 1000 } })).newPage();
    page.setDefaultTimeout(20000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    await page.goto(`${base}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => document.querySelector('#delay-point').options.length > 0);
    return page;
  };
  try {
    await t.test('without a token: Start is refused, saying what to do', async () => {
      const page = await open();
      assert.equal(await page.textContent('#delay-prompt'), 'Stand T0 on P1 and press Start.');
      assert.match(await page.textContent('#delays-in-force'), /anchorA2\+12\.0\+25\.60\.3config/);  // the file's
      await page.click('#delay-start');
      await page.waitForFunction(() => document.querySelector('#delay-status').textContent !== '');
      const text = await page.textContent('#delay-status');
      assert.match(text, /^Start refused \(HTTP 401\): .*needs a token with role admin.* enter an admin token above$/);
      const job = await (await fetch(`${base}/api/v1/calibration/tag-delay`)).json();
      assert.equal(job.state, 'idle', 'nothing started');
      await page.context().close();
    });

    await t.test('with an admin token: start, progress, result, apply, in force', async () => {
      const page = await open();
      await page.fill('#admin-token', admin);
      await page.click('#token-form button[type=submit]');
      await page.fill('#delay-duration', '4');
      await page.click('#delay-start');
      // Progress: seconds and ranges, while collecting.
      await page.waitForFunction(() => document.querySelector('#delay-progress').dataset.state === 'collecting');
      assert.match(await page.textContent('#delay-progress'), /^Collecting: \d+\.\d of 4 s, \d+ ranges$/);
      await page.waitForFunction(() => document.querySelector('#delay-progress').dataset.state === 'done', null, { timeout: 30000 });
      assert.match(await page.textContent('#delay-progress'), /^Done: \d+ ranges in 4\.\d s\.$/);
      const value = await page.textContent('#delay-value');
      const m = value.match(/^T0: \+(\d+\.\d) cm \(\+(\d+\.\d) ticks\) ± (\d+\.\d) cm \((\d+\.\d) ticks\)$/);
      assert.ok(m, value);
      const [cm, ticks, sigmaCm] = [Number(m[1]), Number(m[2]), Number(m[3])];
      assert.ok(Math.abs(cm - TAG_DELAY * 100) < 1.0, `delay ${cm} cm, want 25 cm within 1 cm`);
      assert.ok(Math.abs(ticks * TICK_M * 100 - cm) < 0.1, 'ticks and cm agree');
      assert.ok(sigmaCm > 0 && sigmaCm < 2, `sigma ${sigmaCm} cm`);
      const residuals = await page.$$eval('#delay-residuals tbody tr', (rows) => rows.map((r) => [...r.cells].map((c) => c.textContent)));
      assert.deepEqual(residuals.map((r) => r[0]), ['A0', 'A1', 'A2', 'A3', 'A4']);
      for (const [, cmText, count] of residuals) {
        assert.ok(Math.abs(Number(cmText.replace('\u2212', '-'))) < 2, `residual ${cmText} cm`);
        assert.ok(Number(count) >= 30);
      }
      assert.match(await page.textContent('#delay-verdict'), /^T0's antenna delay is \+2\d\.\d cm .*Every anchor agrees within/);
      assert.equal(await page.isDisabled('#delay-apply'), false);
      await page.click('#delay-apply');
      await page.waitForFunction(() => /^Applied: T0's delay/.test(document.querySelector('#delay-status').textContent));
      await page.waitForFunction(() => [...document.querySelectorAll('#delays-in-force tbody tr')].some((r) => r.cells[1]?.textContent === 'T0'));
      const row = await page.$$eval('#delays-in-force tbody tr', (rows) => rows.map((r) => [...r.cells].map((c) => c.textContent)).find((c) => c[1] === 'T0'));
      assert.equal(row[0], 'tag');
      assert.equal(row[2], `+${cm.toFixed(1)}`);
      assert.equal(row[5], 'tag-delay job at P1');
      // The server applies it: the fusion thread's delays in force, in its health.
      let health;
      for (let i = 0; i < 50; ++i) {
        health = await (await fetch(`${base}/api/v1/health`)).json();
        if (health.antenna_delays.tags.T0) break;
        await new Promise((r) => setTimeout(r, 100));
      }
      assert.ok(Math.abs(health.antenna_delays.tags.T0.delta_m - TAG_DELAY) < 0.01);
      await page.context().close();
    });
    assert.deepEqual(pageErrors, []);
  } finally {
    await browser.close();
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
