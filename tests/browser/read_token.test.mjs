// Browser test of the dashboard against the real server started with --require-read-token:
// without a token the page says that a read token is needed and how to give it; a wrong one is
// called wrong; with a token from `?token=` in the address, or typed into the Administration
// panel, REST (Authorization: Bearer) and the stream (?token=) work and live fixes arrive; a
// token revoked while the page streams (`uwbfuse token revoke`) ends the stream, and the page says
// the token was refused.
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

test('dashboard with --require-read-token', { timeout: 90000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-token-'));
  const db = path.join(tmp, 't.db');
  let server = null, browser = null;
  const pageErrors = [];
  try {
    // Speed 2: the simulated run (172 s) lasts 86 s, longer than this test, so fixes keep coming.
    server = await startServer({ bin, db, speed: 2, extraArgs: ['--require-read-token'] });
    const base = `http://127.0.0.1:${server.port}/`;
    const createToken = (role) => execFileSync(bin, ['token', 'create', '--role', role, '--db', db],
      { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] }).toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
    browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
    // A fresh context per case: sessionStorage (where the tab keeps its token) starts empty.
    const open = async (url) => {
      const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
      const page = await context.newPage();
      page.setDefaultTimeout(15000);
      page.on('pageerror', (e) => pageErrors.push(e.message));
      await page.goto(url, { waitUntil: 'load' });
      return page;
    };
    const tokenNotice = (page) => page.evaluate(() => window.uwbfuse.tokenNotice);

    // The server really refuses reads without a token (so the page has something to explain).
    assert.equal((await fetch(`${base}api/v1/health`)).status, 401);

    await t.test('without a token: a message saying a read token is needed and how to give it', async () => {
      const page = await open(base);
      await page.waitForFunction(() => window.uwbfuse.tokenNotice !== '');
      const text = await tokenNotice(page);
      assert.match(text, /needs a read token/);
      assert.match(text, /--require-read-token/);
      assert.match(text, new RegExp(`${base.replace(/[.:/]/g, '\\$&')}\\?token=TOKEN`));
      assert.match(text, /uwbfuse token create --role read/);
      assert.ok(await page.isVisible('#token-notice'), 'the message is shown');
      assert.notEqual(await page.evaluate(() => window.uwbfuse.connection), 'live');
      assert.equal(await page.evaluate(() => window.uwbfuse.fixesReceived), 0);
      await page.context().close();
    });

    await t.test('a wrong token is called wrong', async () => {
      const page = await open(`${base}?token=uwbf_${'x'.repeat(43)}`);
      await page.waitForFunction(() => window.uwbfuse.tokenNotice !== '');
      assert.match(await tokenNotice(page), /refused this tab's token/);
      await page.context().close();
    });

    await t.test('a wrong token typed into the Administration panel is called wrong at once', async () => {
      const page = await open(base);
      await page.fill('#admin-token', `uwbf_${'y'.repeat(43)}`);
      await page.click('#token-form button[type="submit"]');
      await page.waitForFunction(() => document.getElementById('token-state').dataset.state === 'refused');
      assert.match(await page.textContent('#token-state'), /the server refused this token \(unknown or revoked\)/);
      await page.context().close();
    });

    const token = createToken('read');
    await t.test('with ?token= in the address: live data, and the token leaves the address', async () => {
      const page = await open(`${base}?token=${token}`);
      await page.waitForFunction(() => window.uwbfuse.connection === 'live');
      await page.waitForFunction(() => window.uwbfuse.fixesReceived >= 5);
      assert.ok(!page.url().includes(token), `the token is not kept in the address: ${page.url()}`);
      assert.equal(await page.evaluate(() => sessionStorage.getItem('uwbfuse.token')), token);
      assert.equal(await tokenNotice(page), '');
      // REST with the bearer token: the anchors (3 in the simulator) reached the admin table and
      // the health panel filled in.
      await page.waitForFunction(() => document.querySelectorAll('#anchors-edit tbody tr').length === 3);
      assert.ok(await page.isHidden('#api-notice'), 'no REST call failed');
      const fix = await page.evaluate(() => window.uwbfuse.lastFix);
      assert.ok(Object.keys(fix).length >= 1, 'a tag has a live fix');
      await page.context().close();
    });

    await t.test('with the token typed into the Administration panel: the stream opens at once', async () => {
      const page = await open(base);
      await page.waitForFunction(() => window.uwbfuse.tokenNotice !== '');
      await page.fill('#admin-token', token);
      await page.click('#token-form button[type="submit"]');
      await page.waitForFunction(() => window.uwbfuse.connection === 'live', null, { timeout: 5000 });
      await page.waitForFunction(() => document.getElementById('token-state').dataset.state === 'accepted');
      assert.match(await page.textContent('#token-state'), /the server accepts it/);
      const before = await page.evaluate(() => window.uwbfuse.fixesReceived);
      await page.waitForFunction((n) => window.uwbfuse.fixesReceived > n, before);
      assert.equal(await tokenNotice(page), '');
      await page.context().close();
    });

    await t.test('the token revoked while streaming: the stream ends and the page says why', async () => {
      const doomed = createToken('read');
      const id = execFileSync(bin, ['token', 'list', '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
        .toString().split('\n').map((l) => l.trim().split(/\s+/)).filter((f) => /^\d+$/.test(f[0])).map((f) => Number(f[0]))
        .reduce((a, b) => Math.max(a, b), 0);  // the newest token is this one
      const page = await open(`${base}?token=${doomed}`);
      await page.waitForFunction(() => window.uwbfuse.connection === 'live');
      execFileSync(bin, ['token', 'revoke', String(id), '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] });
      await page.waitForFunction(() => window.uwbfuse.connection !== 'live', null, { timeout: 5000 });
      await page.waitForFunction(() => window.uwbfuse.tokenNotice !== '');
      assert.match(await tokenNotice(page), /refused this tab's token/);
      await page.context().close();
    });

    assert.deepEqual(pageErrors, [], 'no script errors');
  } finally {
    if (browser) await browser.close();
    if (server) {
      const r = await stopServer(server);
      assert.ok(!r.timedOut, 'the server stopped on SIGTERM');
    }
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
