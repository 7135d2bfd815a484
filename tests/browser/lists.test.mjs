// Browser test of the tag and anchor lists in Debian's Chromium:
//   - against a real `uwbfuse serve --sim paper`: the tag's last seen, fix rate, quality, source,
//     speed, range offset and rejected share, and per anchor the range rate, rejected (NLOS)
//     share, last seen and configured position, each compared with what the server reports
//     (/api/v1/tracking, /anchors, /tags);
//   - against a real serve of a live file source (a simulated ceiling-cart recording, anchors
//     configured a few cm off): after a live survey, the surveyed positions beside the configured;
//   - against the benchmark's feed (three tags of quality ok, degraded and reinit): the search box
//     and the quality and source filters.
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/lists.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';
import { startFeed } from './feed_server.mjs';
import { surveySite } from './survey_site.mjs';

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');
const numberIn = (text) => Number(/-?[\d,]+(\.\d+)?/.exec(text)[0].replace(/,/g, ''));
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';

// The cells of a list row as {field: text}.
const rowCells = (page, selector) => page.$eval(selector, (tr) => Object.fromEntries([...tr.cells].map((c) => [c.dataset.field, c.textContent])));

test('tag and anchor lists against a real serve', { timeout: 150000 }, async (t) => {
  const bin = serverBinary();
  assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-lists-'));
  const db = path.join(tmp, 't.db');
  let server = null, browser = null;
  const pageErrors = [];
  try {
    // Speed 2: the run lasts the whole test, so fixes and ranges keep arriving.
    server = await startServer({ bin, db, speed: 2 });
    const base = `http://127.0.0.1:${server.port}/`;
    const get = async (p) => (await fetch(`${base}api/v1/${p}`)).json();
    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
    const page = await (await browser.newContext({ viewport: { width: 1366, height: 900 }, deviceScaleFactor: 1 })).newPage();
    page.setDefaultTimeout(15000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    await page.goto(base, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live');
    const step = (name, fn) => t.test(name, fn);

    await step('the server lists the tag and anchors with their ranges (GET /api/v1/tracking)', async () => {
      let tr = null;
      for (let i = 0; i < 40; i++) {
        tr = await get('tracking');
        if (tr.tags.length && tr.tags[0].range_offset_m !== null && tr.anchors.every((a) => a.ranges > 0)) break;
        await sleep(250);
      }
      assert.deepEqual(tr.tags.map((x) => x.tag), ['T0']);
      const anchors = (await get('anchors')).anchors;
      assert.deepEqual(tr.anchors.map((a) => a.id), anchors.map((a) => a.id), 'every configured anchor, in order');
      for (const a of tr.anchors) {
        assert.ok(a.configured && a.ranges > 0 && a.ranges_rejected <= a.ranges, JSON.stringify(a));
        assert.ok(Math.abs(a.rejected_share - a.ranges_rejected / a.ranges) < 1e-12);
        assert.ok(Math.abs(tr.now_ts - a.last_ts) < 2000, `${a.id} ranged in the last 2 s`);
      }
      const tag = tr.tags[0];
      assert.equal(tag.ranges, tr.anchors.reduce((s, a) => s + a.ranges, 0), 'the tag\'s ranges are the anchors\' ranges');
      assert.equal(tag.ranges_rejected, tr.anchors.reduce((s, a) => s + a.ranges_rejected, 0));
      // The simulated tag's antenna delay error (RangeModelConfig common_offset_m plus the anchors'
      // mean bias) is a few cm: the estimate must be in that range, not 0 or metres.
      assert.ok(Math.abs(tag.range_offset_m) < 0.3 && tag.range_offset_sigma_m > 0, JSON.stringify(tag));
    });

    await step('the tag list: last seen, rate, quality, source, speed, offset, rejected, zone', async () => {
      // The lists refresh only while near the screen (main.js): go to them, as a user does.
      await page.locator('#lists-title').scrollIntoViewIfNeeded();
      await sleep(3500); // the rate meter averages over complete seconds
      await page.waitForSelector('#tag-list tr[data-tag="T0"]');
      const c = await rowCells(page, '#tag-list tr[data-tag="T0"]');
      const tr = (await get('tracking')).tags[0];
      assert.ok(numberIn(c.seen) < 2 && /s ago$/.test(c.seen), `last seen: ${c.seen}`);
      // The simulator makes both sources at the paper's rate; at --speed 2 the tag's fixes/s is
      // what the page counted from the stream, compared with the stream's own message rate.
      const perSecond = numberIn(await page.textContent('#msg-rate'));
      assert.match(c.rate, /fixes\/s$/);
      assert.ok(Math.abs(numberIn(c.rate) - perSecond) <= Math.max(2, 0.3 * perSecond), `rate ${c.rate} vs the stream's ${perSecond} msg/s`);
      const fixQuality = await page.textContent('#fix-table tr[data-tag="T0"][data-source="fused"] td[data-field="quality"]');
      assert.equal(c.quality, fixQuality, 'quality as the last-fix table');
      assert.match(c.source, tr.imu_output ? /EKF fused \(UWB \+ IMU\)/ : /EKF fused \(ranges only\)/);
      assert.match(c.speed, /^\d+\.\d\d m\/s$/);
      const fix = (await get('tags')).tags[0].last.fused;
      assert.ok(Math.abs(numberIn(c.speed) - Math.hypot(fix.vx, fix.vy)) < 0.5, `speed ${c.speed} near the fused velocity`);
      const [offCm, sigmaCm] = c.offset.match(/-?\d+\.\d/g).map(Number);
      assert.match(c.offset, /cm ± .* cm$/);
      assert.ok(Math.abs(offCm - tr.range_offset_m * 100) < 1.0, `offset ${c.offset} vs ${tr.range_offset_m} m`);
      assert.ok(sigmaCm >= 0);
      assert.ok(Math.abs(numberIn(c.rejected) - tr.rejected_share * 100) < 1.0, `rejected ${c.rejected} vs ${tr.rejected_share}`);
      assert.equal(c.zone, '\u2013', 'no zones on this server: a dash');
      assert.equal(await page.textContent('#tag-summary'), '1 tag');
    });

    await step('search and source filter narrow the tag list', async () => {
      await page.fill('#tag-search', 'zz');
      await page.waitForFunction(() => document.querySelectorAll('#tag-list tbody tr').length === 0);
      assert.equal(await page.textContent('#tag-summary'), '0 of 1 tag match');
      await page.fill('#tag-search', 't0');
      await page.waitForFunction(() => document.querySelectorAll('#tag-list tbody tr').length === 1);
      await page.selectOption('#tag-source', 'uwb');
      await page.waitForFunction(() => document.querySelectorAll('#tag-list tbody tr').length === 0);
      await page.selectOption('#tag-source', 'all');
      await page.fill('#tag-search', '');
    });

    await step('the anchor list: range rate, rejected share, last seen, configured position', async () => {
      const anchors = (await get('anchors')).anchors;
      const a = await get('tracking');
      await sleep(3000);
      const b = await get('tracking');
      const rest = new Map(b.anchors.map((x) => [x.id, x]));
      const rates = new Map(b.anchors.map((x) => [x.id, (x.ranges - a.anchors.find((y) => y.id === x.id).ranges) / ((b.snapshot_ts - a.snapshot_ts) / 1000)]));
      for (const anchor of anchors) {
        const c = await rowCells(page, `#anchor-list tr[data-anchor="${anchor.id}"]`);
        const r = rest.get(anchor.id);
        assert.match(c.rate, /ranges\/s$/);
        const want = rates.get(anchor.id);
        assert.ok(want > 0 && Math.abs(numberIn(c.rate) - want) <= 0.35 * want, `${anchor.id}: rate ${c.rate} vs ${want.toFixed(1)} over REST`);
        assert.ok(Math.abs(numberIn(c.rejected) - r.rejected_share * 100) < 1.0, `${anchor.id}: ${c.rejected} vs ${r.rejected_share}`);
        assert.ok(numberIn(c.seen) < 2, `${anchor.id}: last seen ${c.seen}`);
        assert.equal(c.configured, `${anchor.x.toFixed(3)}, ${anchor.y.toFixed(3)}, ${anchor.z.toFixed(3)}`);
        assert.equal(c.surveyed, 'not surveyed');
      }
    });

    await page.locator('#lists-title').scrollIntoViewIfNeeded();
    await page.screenshot({ path: path.join(ARTIFACTS, 'lists.png') });
    await step('no page errors', () => assert.deepEqual(pageErrors, []));
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server, 'SIGTERM', 5000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});

test('anchor list: surveyed beside configured, on a live source', { timeout: 150000 }, async () => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-lists-live-'));
  const { config } = surveySite(bin, tmp);
  const db = path.join(tmp, 't.db');
  const server = await startServer({ bin, db, sim: false, extraArgs: ['--config', config] });
  const browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
  try {
    const base = `http://127.0.0.1:${server.port}/`;
    const get = async (p) => (await fetch(`${base}api/v1/${p}`)).json();
    const page = await (await browser.newContext({ viewport: { width: 1366, height: 900 } })).newPage();
    page.setDefaultTimeout(15000);
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(e.message));
    await page.goto(base, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live');
    await page.locator('#lists-title').scrollIntoViewIfNeeded();  // the lists refresh near the screen
    // The live run's numbers reach the list too (LiveRun's snapshot, not the simulator's).
    await page.waitForFunction(() => window.uwbfuse.anchorList.length === 5 && window.uwbfuse.anchorList.every((a) => a.ranges > 0));
    // After a live survey the surveyed positions stand beside the configured ones.
    const token = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
      .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
    const r = await fetch(`${base}api/v1/survey`, { method: 'POST', headers: { Authorization: `Bearer ${token}`, 'Content-Type': 'application/json' }, body: '{"duration_s":4}' });
    assert.equal(r.status, 202);
    let s = null;
    for (let i = 0; i < 120; i++) {
      s = await get('survey');
      if (!['collecting', 'solving'].includes(s.state)) break;
      await sleep(250);
    }
    assert.equal(s.state, 'done', JSON.stringify(s).slice(0, 300));
    const surveyed = s.result.anchors;
    assert.ok(surveyed.length >= 3);
    // The page asks for the survey every 10 s.
    await page.waitForFunction((id) => !/not surveyed/.test(document.querySelector(`#anchor-list tr[data-anchor="${id}"] td[data-field="surveyed"]`).textContent),
      surveyed[0].id, { timeout: 15000 });
    for (const a of surveyed) {
      const c = await rowCells(page, `#anchor-list tr[data-anchor="${a.id}"]`);
      assert.equal(c.surveyed, `${a.x.toFixed(3)}, ${a.y.toFixed(3)}, ${a.z.toFixed(3)}`);
      assert.equal(c.difference, `${(a.difference_m.total * 100).toFixed(1)} cm`);
    }
    await page.locator('#lists-title').scrollIntoViewIfNeeded();
    await page.screenshot({ path: path.join(ARTIFACTS, 'lists-surveyed.png') });

    assert.deepEqual(pageErrors, []);
  } finally {
    await browser.close().catch(() => {});
    await stopServer(server, 'SIGTERM', 5000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});

test('tag list filters by quality and source over three tags', { timeout: 60000 }, async () => {
  const QUALITY = ['ok', 'degraded', 'reinit'];
  const feed = await startFeed({ tags: 3, hz: 10, quality: (k) => QUALITY[k] });
  const browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS });
  try {
    const page = await (await browser.newContext({ viewport: { width: 1366, height: 900 } })).newPage();
    page.setDefaultTimeout(15000);
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`http://127.0.0.1:${feed.port}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => document.querySelectorAll('#tag-list tbody tr').length === 3);
    const shown = () => page.$$eval('#tag-list tbody tr', (rows) => rows.map((r) => r.dataset.tag));
    const settle = async (n) => page.waitForFunction((k) => document.querySelectorAll('#tag-list tbody tr').length === k, n);
    assert.deepEqual(await shown(), ['T0', 'T1', 'T2']);
    for (const [k, q] of QUALITY.entries()) {
      await page.selectOption('#tag-quality', q);
      await settle(1);
      assert.deepEqual(await shown(), [`T${k}`], `quality ${q}`);
      assert.equal(await page.textContent(`#tag-list tr[data-tag="T${k}"] td[data-field="quality"]`), q);
    }
    await page.selectOption('#tag-quality', 'stale');
    await settle(0);
    await page.selectOption('#tag-quality', 'all');
    await page.fill('#tag-search', 't2');
    await settle(1);
    assert.deepEqual(await shown(), ['T2']);
    await page.fill('#tag-search', '');
    await page.selectOption('#tag-source', 'fused');
    await settle(3);
    assert.equal(await page.textContent('#tag-summary'), '3 tags');
    assert.deepEqual(errors, []);
  } finally {
    await browser.close().catch(() => {});
    await feed.close();
  }
});
