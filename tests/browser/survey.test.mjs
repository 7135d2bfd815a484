// Browser test of the live anchor survey on the dashboard (docs/dashboard.md "Survey anchors",
// docs/commissioning.md "Live survey"): a ceiling-cart recording from `uwbfuse simulate` (its
// anchor lines removed) is the running source of a real server whose anchors are configured a
// few cm off the recording's true ones. Without a token and with a read token the Start button
// is refused with the HTTP status and what to do; with an admin token the survey runs to done,
// the table shows each surveyed anchor (within 5 cm of the truth) beside the configured one,
// Apply (confirmed) replaces the anchors, and Restore in the versions list brings the old back.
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
import { DISPLACED, surveySite } from './survey_site.mjs';


test('the live survey on the dashboard', { timeout: 150000 }, async () => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-survey-'));
  const { truth, configured, config } = surveySite(bin, tmp);
  const db = path.join(tmp, 'survey.db');
  const createToken = (role) => execFileSync(bin, ['token', 'create', '--role', role, '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
    .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
  const readToken = createToken('read');
  const adminToken = createToken('admin');
  const server = await startServer({ bin, db, sim: false, extraArgs: ['--config', config] });
  const base = `http://127.0.0.1:${server.port}`;
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const pageErrors = [];
  try {
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 900 } })).newPage();
    page.setDefaultTimeout(15000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    const dialogs = [];
    page.on('dialog', (d) => { dialogs.push(d.message()); d.accept(); });
    await page.goto(`${base}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => /^idle/.test(document.getElementById('survey-progress-text').textContent));
    const statusOf = () => page.evaluate(() => { const s = document.getElementById('survey-status'); return { text: s.textContent, status: s.dataset.status }; });
    const useToken = async (token) => { await page.fill('#admin-token', token); await page.click('#token-form button[type="submit"]'); };

    // Without a token, then with a read token: refused, saying why and what to do.
    await page.fill('#survey-duration', '12');
    await page.click('#survey-start');
    await page.waitForFunction(() => document.getElementById('survey-status').dataset.status === '401');
    assert.match((await statusOf()).text, /^Start survey refused \(HTTP 401\): .*needs a token with role admin.*uwbfuse token create --role admin/);
    await useToken(readToken);
    await page.click('#survey-start');
    await page.waitForFunction(() => document.getElementById('survey-status').dataset.status === '403');
    assert.match((await statusOf()).text, /^Start survey refused \(HTTP 403\).*admin role/);
    assert.equal((await (await fetch(`${base}/api/v1/survey`)).json()).state, 'idle', 'nothing started');
    // A duration out of range is refused before it is sent.
    await useToken(adminToken);
    await page.fill('#survey-duration', '0');
    await page.click('#survey-start');
    await page.waitForFunction(() => /duration must be from 1 to 3600 s/.test(document.getElementById('survey-status').textContent));

    // With an admin token: progress, then the result beside the configured layout.
    await page.fill('#survey-duration', '12');
    await page.click('#survey-start');
    await page.waitForFunction(() => /^Start survey: collecting anchor-to-anchor ranges for 12 s/.test(document.getElementById('survey-status').textContent));
    await page.waitForFunction(() => /^collecting · .* of 12 s of ranges · .* elapsed · \d+ ranges · \d+ pairs/.test(document.getElementById('survey-progress-text').textContent));
    assert.equal(await page.isDisabled('#survey-start'), true, 'one survey at a time');
    await page.waitForSelector('#survey-anchors', { timeout: 40000 });
    assert.match(await page.textContent('#survey-progress-text'), /^done · 12 s of 12 s of ranges · .* · \d{3} ranges · 10 pairs/);
    assert.equal(await page.evaluate(() => document.getElementById('survey-progress').value), 1);
    const headers = await page.$$eval('#survey-anchors thead th', (ths) => ths.map((t) => t.textContent));
    assert.deepEqual(headers, ['anchor', 'x ± σ (m)', 'y ± σ (m)', 'z ± σ (m)', 'z from', 'configured x, y, z (m)', 'Δx (cm)', 'Δy (cm)', 'Δz (cm)', '|Δ| (cm)']);
    const rows = await page.$$eval('#survey-anchors tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
    assert.equal(rows.length, 5);
    for (const [id, x, y, , zFrom, conf, dx, dy] of rows) {
      const [sx, sigx] = x.split(' ± ').map(Number);
      const [sy] = y.split(' ± ').map(Number);
      assert.ok(Math.hypot(sx - truth[id][0], sy - truth[id][1]) < 0.05, `${id} surveyed at ${x}, ${y}; truth ${truth[id]}`);
      assert.ok(sigx > 0, `${id}: a 1-sigma is shown`);
      assert.equal(zFrom, 'configured');
      assert.match(conf, /^-?\d+\.\d{3}, -?\d+\.\d{3}, \d+\.\d{3}$/);
      assert.ok(Math.abs(Number(dx) / 100 + DISPLACED[id][0]) < 0.05, `${id}: Δx ${dx} cm`);
      assert.ok(Math.abs(Number(dy) / 100 + DISPLACED[id][1]) < 0.05, `${id}: Δy ${dy} cm`);
    }
    assert.match(await page.textContent('#survey-summary'), /^In the configured frame \(rigid fit over 5 anchors: rms \d\.\d cm, rotation -?\d+\.\d\d°(, reflected)?\)\. Common range bias -?\d\.\d ± \d\.\d cm; rms pair residual \d\.\d cm\.$/);
    assert.equal(await page.$$eval('#survey-pairs tbody tr', (trs) => trs.length), 10);
    await page.locator('#survey').scrollIntoViewIfNeeded();

    // Apply (confirmed): the anchors are the survey's; the displaced layout is a version.
    await page.click('#survey-apply');
    await page.waitForFunction(() => /^Apply survey: 5 anchors stored; the previous layout is version \d+$/.test(document.getElementById('survey-status').textContent));
    assert.match(dialogs.at(-1), /Replace the configured anchors with the 5 surveyed ones/);
    const served = (await (await fetch(`${base}/api/v1/anchors`)).json()).anchors;
    for (const a of served) assert.ok(Math.hypot(a.x - truth[a.id][0], a.y - truth[a.id][1]) < 0.05, `${a.id} applied`);
    await page.waitForSelector('#survey-apply', { state: 'hidden' });  // applied once
    await page.waitForFunction(() => / Applied\.$/.test(document.getElementById('survey-summary').textContent));
    await page.waitForSelector('#anchor-versions button[data-version]');
    const version = await page.$$eval('#anchor-versions tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent))[0]);
    assert.equal(version[2], 'survey apply');
    assert.match(version[3], /^A0 \(\d+\.\d\d, \d+\.\d\d, \d+\.\d\d\)/);

    // Restore: the configured layout is back.
    await page.click(`#anchor-versions button[data-version="${version[0]}"]`);
    await page.waitForFunction((v) => new RegExp(`^Restore version ${v}: 5 anchors stored`).test(document.getElementById('survey-status').textContent), version[0]);
    assert.deepEqual((await (await fetch(`${base}/api/v1/anchors`)).json()).anchors, configured);
    await page.waitForFunction(() => document.querySelector('#anchor-versions tbody tr th')?.textContent !== undefined
      && /restore of version/.test(document.querySelector('#anchor-versions tbody tr').textContent));
    assert.deepEqual(pageErrors, []);
    await page.context().close();
  } finally {
    await browser.close();
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
