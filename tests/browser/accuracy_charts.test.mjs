// Browser test of the accuracy charts' scales against the real server: each
// histogram has bins of its own source's errors, the scatter's axes fit the offsets they show, and
// the CDF's median / 95 % marks and hover readout give the quantiles of the stored fixes.
//
// What was drawn is read from window.uwbfuse.accuracy (the bins, axes and marks handed to the
// canvas); the quantiles are computed here from GET /api/v1/fixes with the page's rule (F >= q).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';
import { allFixesOverRest, waitForRunStopped } from './rest_reads.mjs';

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');

const quantile = (sorted, q) => sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];

test('accuracy charts: scales of their own errors, CDF marks and hover', { timeout: 90000 }, async () => {
  const bin = serverBinary();
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-acc-'));
  let server = null, browser = null;
  const errors = [];
  try {
    server = await startServer({ bin, db: path.join(tmp, 't.db'), speed: 20 });
    const base = `http://127.0.0.1:${server.port}/`;
    browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1 })).newPage();
    page.setDefaultTimeout(15000);
    page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
    page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
    await page.goto(base, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live');

    // The simulated run ends by itself: then the stored fixes are all there is.
    const runId = (await (await fetch(`${base}api/v1/health`)).json()).run.id;
    await waitForRunStopped(base, runId);
    // The run's last fixes may still be on their way to the database when it is marked stopped:
    // the stored fixes are read again until they match what the page holds (stream and REST).
    const cm = {};
    for (let i = 0; ; i++) {
      const withErr = (await allFixesOverRest(base, { run: String(runId) })).filter((f) => f.err !== null && f.ref_point !== null);
      for (const s of ['uwb', 'fused']) cm[s] = withErr.filter((f) => f.source === s).map((f) => f.err * 100).sort((a, b) => a - b);
      const got = await page.evaluate(() => window.uwbfuse.samples);
      if (got.uwb === cm.uwb.length && got.fused === cm.fused.length) break;
      assert.ok(i < 20, `samples in the page ${JSON.stringify(got)}, stored: uwb ${cm.uwb.length}, fused ${cm.fused.length}; ${errors.join('; ')}`);
      await sleep(500);
    }
    assert.ok(cm.fused.length > 20 && cm.uwb.length > 20, `fixes on reference points: uwb ${cm.uwb.length}, fused ${cm.fused.length}`);
    await page.locator('#accuracy-title').scrollIntoViewIfNeeded();
    await sleep(1200); // one redraw period
    const acc = await page.evaluate(() => window.uwbfuse.accuracy);
    assert.ok(acc, 'window.uwbfuse.accuracy describes the drawn charts');

    // Histograms: each source's bins span that source's errors (up to its 99th percentile at least).
    const edges = { uwb: acc.hist.uwb.edges, fused: acc.hist.fused.edges };
    assert.notDeepEqual(edges.fused, edges.uwb, 'the fused histogram has bins of its own');
    for (const s of ['uwb', 'fused']) {
      const e = edges[s], max = cm[s].at(-1);
      assert.equal(e[0], 0, `${s}: bins start at 0 cm`);
      assert.ok(e.length >= 6, `${s}: at least 5 bins (${e.length - 1}): ${e.join(' ')}`);
      assert.ok(e.at(-1) >= quantile(cm[s], 0.99), `${s}: the last edge ${e.at(-1)} cm reaches the 99th percentile ${quantile(cm[s], 0.99)} cm`);
      assert.ok(e.at(-1) <= 1.5 * max + (e[1] - e[0]), `${s}: the last edge ${e.at(-1)} cm is not far beyond the largest error ${max} cm`);
      const counted = acc.hist[s].counts.reduce((a, b) => a + b, 0);
      assert.equal(counted, cm[s].length, `${s}: every fix in a bin`);
      assert.match(acc.hist[s].label, /\(cm\).*bins of [\d.]+ cm/, acc.hist[s].label);
    }

    // Scatter: symmetric about 0 and within a small factor of the largest offset it shows.
    const sc = acc.scatter;
    assert.ok(sc.maxOffset > 0, `largest offset ${sc.maxOffset} cm`);
    assert.ok(Math.abs(sc.x.min + sc.x.max) < 1e-9 && Math.abs(sc.y.min + sc.y.max) < 1e-9, `symmetric: ${JSON.stringify(sc)}`);
    const half = Math.max(sc.x.max, sc.y.max);
    assert.ok(half >= sc.maxOffset && half <= 2 * sc.maxOffset, `axes ±${half} cm for offsets up to ${sc.maxOffset} cm`);
    assert.match(sc.label, /\(cm\)/);

    // CDF marks: the median and 95 % of each source, as computed here from the stored fixes.
    for (const s of ['uwb', 'fused']) {
      const marks = acc.cdf.marks.filter((m) => m.source === s);
      assert.deepEqual(marks.map((m) => m.q), [0.5, 0.95], `${s}: a median and a 95 % mark`);
      for (const m of marks) {
        const want = quantile(cm[s], m.q);
        assert.ok(Math.abs(m.value - want) < 1e-9, `${s} q=${m.q}: mark at ${m.value} cm, stored fixes give ${want} cm`);
        assert.equal(m.text, `${m.q === 0.5 ? 'median' : '95 %'} ${want.toFixed(1)} cm`);
      }
    }

    // Hover: the error under the pointer and each source's share of fixes at or below it.
    const box = await page.$eval('#err-cdf', (c) => { const r = c.getBoundingClientRect(); return { x: r.x, y: r.y, w: r.width, h: r.height }; });
    await page.mouse.move(box.x + box.w * 0.55, box.y + box.h * 0.5);
    await page.waitForSelector('#err-cdf-hover:not([hidden])', { timeout: 3000 });
    const text = await page.textContent('#err-cdf-hover');
    const m = /error (\d+(?:\.\d+)?) cm/.exec(text);
    assert.ok(m, `the readout gives the error: ${text}`);
    const x = Number(m[1]);
    for (const [s, label] of [['uwb', 'UWB-only'], ['fused', 'EKF fused']]) {
      const pm = new RegExp(`${label} (\\d+(?:\\.\\d)?) %`).exec(text);
      assert.ok(pm, `the readout gives the ${label} share: ${text}`);
      // The readout rounds the error to 0.1 cm: the share is that of an error within 0.05 cm of it.
      const lo = cm[s].filter((v) => v <= x - 0.05).length / cm[s].length * 100;
      const hi = cm[s].filter((v) => v <= x + 0.05).length / cm[s].length * 100;
      assert.ok(Number(pm[1]) >= lo - 0.05 && Number(pm[1]) <= hi + 0.05, `${label}: ${pm[1]} % at ${x} cm, stored fixes ${lo.toFixed(1)}..${hi.toFixed(1)} %`);
    }
    await page.screenshot({ path: path.join(ARTIFACTS, 'accuracy-scales.png') });
    await page.locator('#scatter-grid').screenshot({ path: path.join(ARTIFACTS, 'accuracy-scatter.png') });
    await page.mouse.move(5, 5);
    await page.waitForSelector('#err-cdf-hover[hidden]', { state: 'attached', timeout: 3000 });
    assert.deepEqual(errors, []);
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server, 'SIGTERM', 5000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
