// Browser test of the dashboard against the real server: headless Chromium (Debian's) loads the
// page served by `uwbfuse serve --sim paper`, and we check what a user would see: the
// connection goes live, positions arrive and move, the plan is drawn, the error tables fill,
// the page notices a dead server and recovers when it comes back, and the server exits cleanly.
//
// Run from the repo root: npm ci --prefix tests/browser && node --test tests/browser/
// Env: UWBFUSE_BIN (default build/server/cli/uwbfuse), CHROMIUM (default /usr/bin/chromium).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');
const DPR = 2; // exercise the high-DPI path of the canvas

// Console errors the browser itself logs while the server is down (failed socket attempts);
// only tolerated between killing the server and the page being live again.
const OUTAGE_NOISE = [/WebSocket connection to .* failed/i, /ERR_CONNECTION_REFUSED/, /ERR_CONNECTION_RESET/,
  /ERR_EMPTY_RESPONSE/, /Failed to load resource/];

// Pixels of the canvas whose colour is the CSS colour `cssVarName` (the colour is resolved by
// the browser, so any CSS syntax works), and pixels that differ from the top-left background.
function canvasColourCount(page, cssVarName) {
  return page.evaluate((name) => {
    const canvas = document.getElementById('plan');
    const colour = getComputedStyle(document.documentElement).getPropertyValue(name).trim();
    const probe = document.createElement('canvas').getContext('2d', { willReadFrequently: true });
    probe.fillStyle = colour;
    probe.fillRect(0, 0, 1, 1);
    const [r, g, b] = probe.getImageData(0, 0, 1, 1).data;
    const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    const [br, bg, bb] = [data[0], data[1], data[2]];
    let match = 0, nonBackground = 0;
    for (let i = 0; i < data.length; i += 4) {
      if (Math.abs(data[i] - r) <= 6 && Math.abs(data[i + 1] - g) <= 6 && Math.abs(data[i + 2] - b) <= 6) match++;
      if (data[i] !== br || data[i + 1] !== bg || data[i + 2] !== bb) nonBackground++;
    }
    return { colour, match, nonBackground, total: data.length / 4, width: canvas.width, height: canvas.height,
      cssWidth: canvas.clientWidth, cssHeight: canvas.clientHeight, dpr: window.devicePixelRatio };
  }, cssVarName);
}

const cellNumber = (page, selector) => page.$eval(selector, (el) => el.textContent.trim());

test('dashboard against the real server', { timeout: 90000 }, async (t) => {
  const bin = serverBinary();
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-browser-'));
  const db = path.join(tmp, 't.db');

  let server = null, browser = null;
  const consoleErrors = [];
  let outage = false;
  try {
    // The browser starts first: the motion checks and the "live" state (fixes arriving, not a
    // finished run) have to happen inside the simulated run (nine 15 s stops): at --speed 4 it
    // lasts about 34 s of wall time, enough on a loaded machine, where the page took 10-15 s to
    // connect and a --speed 20 run (8 s) was over by then.
    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
    const context = await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: DPR });
    const page = await context.newPage();
    page.setDefaultTimeout(15000);
    page.on('console', (m) => {
      if (m.type() !== 'error') return;
      const text = m.text();
      if (outage && OUTAGE_NOISE.some((re) => re.test(text))) return;
      consoleErrors.push(`console: ${text}`);
    });
    page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));

    // Steps build on each other; after a failure the rest are skipped rather than timing out.
    let failed = null;
    const step = (name, fn) => t.test(name, { skip: failed ? `after failed step "${failed}"` : false }, async (st) => {
      try { await fn(st); } catch (e) { failed = name; throw e; }
    });

    server = await startServer({ bin, db, speed: 4 });
    const base = `http://127.0.0.1:${server.port}/`;
    t.diagnostic(`server on ${base}`);

    await step('page loads and the connection becomes live', async () => {
      const res = await page.goto(base, { waitUntil: 'load', timeout: 15000 });
      assert.equal(res.status(), 200, 'GET / status');
      await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live', null, { timeout: 15000 });
      await page.waitForSelector('#conn-state[data-state="live"]', { timeout: 5000 });
      assert.match(await page.textContent('#conn-state'), /live/);
    });

    await step('positions arrive and move', async () => {
      await page.waitForFunction(() => {
        const lf = window.uwbfuse.lastFix;
        return Object.values(lf).some((s) => s.fused && s.uwb);
      }, null, { timeout: 15000 });
      const a = await page.evaluate(() => ({ n: window.uwbfuse.fixesReceived, last: window.uwbfuse.lastFix }));
      // Two seconds: the whole simulated run lasts only some seconds of wall time.
      await sleep(2000);
      const b = await page.evaluate(() => ({ n: window.uwbfuse.fixesReceived, last: window.uwbfuse.lastFix }));
      assert.ok(b.n > a.n, `fixesReceived grows (${a.n} -> ${b.n})`);
      assert.equal(await page.evaluate(() => window.uwbfuse.streamInWorker), true, 'the stream is decoded in the worker');
      const tag = Object.keys(b.last).find((k) => a.last[k] && a.last[k].fused && b.last[k].fused);
      assert.ok(tag, 'a tag with a fused fix in both samples');
      const fa = a.last[tag].fused, fb = b.last[tag].fused;
      assert.ok(fb.t > fa.t, `fused fix time advances (${fa.t} s -> ${fb.t} s)`);
      const moved = Math.hypot(fb.x - fa.x, fb.y - fa.y);
      assert.ok(moved > 0, `fused position changes between samples (moved ${moved} m)`);
      for (const f of [fb, b.last[tag].uwb]) {
        // Anchors span 1.2 m; anything far outside is a unit or frame error, not noise.
        assert.ok(f.x > -1 && f.x < 2.2 && f.y > -1 && f.y < 2.2, `fix inside the area: (${f.x}, ${f.y}) m`);
      }
      // The last-fix table shows the same numbers with 3 decimals and units.
      const x = await page.textContent(`#fix-table tr[data-tag="${tag}"][data-source="fused"] td[data-field="x"]`);
      assert.match(x.trim(), /^-?\d+\.\d{3} m$/, 'last fix x in metres, 3 decimals');
      const age = await page.textContent(`#fix-table tr[data-tag="${tag}"][data-source="fused"] td[data-field="age"]`);
      assert.match(age.trim(), /^\d+(\.\d)? s$/, 'age in seconds');
      assert.match(await page.textContent('#msg-rate'), /^\d+(\.\d)? msg\/s$/, 'message rate with unit');
    });

    await step('plan canvas is drawn at device resolution with the fused marker', async () => {
      await sleep(300); // at least one animation frame after the last checks
      const px = await canvasColourCount(page, '--c-fused');
      assert.equal(px.width, Math.round(px.cssWidth * DPR), 'backing store is devicePixelRatio x CSS width');
      assert.equal(px.height, Math.round(px.cssHeight * DPR), 'backing store is devicePixelRatio x CSS height');
      // A 7 CSS px disc at DPR 2 has about 600 solid pixels; edges are anti-aliased.
      assert.ok(px.match >= 100, `pixels of the fused colour ${px.colour}: ${px.match}`);
      assert.ok(px.nonBackground > px.total * 0.01, `canvas is not blank (${px.nonBackground} of ${px.total} drawn)`);
      const uwb = await canvasColourCount(page, '--c-uwb');
      assert.ok(uwb.match >= 20, `pixels of the UWB colour ${uwb.colour}: ${uwb.match}`);
    });

    await step('stats tables fill with centimetre values', async () => {
      const numeric = (s) => /^\d+(\.\d+)?$/.test(s);
      await page.waitForFunction(() => ['uwb', 'fused'].every((s) => {
        const td = document.querySelector(`#stats-table td[data-source="${s}"][data-stat="mean"]`);
        return td && /^\d+(\.\d+)?$/.test(td.textContent.trim());
      }), null, { timeout: 20000 });
      const header = await page.textContent('#stats-table thead');
      assert.match(header, /mean \(cm\)/);
      assert.match(header, /max \(cm\)/);
      for (const s of ['uwb', 'fused']) {
        const mean = await cellNumber(page, `#stats-table td[data-source="${s}"][data-stat="mean"]`);
        const max = await cellNumber(page, `#stats-table td[data-source="${s}"][data-stat="max"]`);
        const n = await cellNumber(page, `#stats-table td[data-source="${s}"][data-stat="n"]`);
        assert.ok(numeric(mean) && numeric(max), `${s}: mean "${mean}" and max "${max}" are numbers`);
        assert.ok(Number(n.replace(/,/g, '')) > 0, `${s}: N = ${n} > 0`);
        // Values are shown in cm, so the UWB-only error (about 14 cm on the simulated table) reads
        // between 0.5 and 100 (metres would be < 1); the fused one can be below a centimetre.
        assert.ok(Number(max) >= Number(mean), `${s}: max ${max} cm >= mean ${mean} cm`);
        const low = s === 'uwb' ? 0.5 : 0;
        assert.ok(Number(mean) > low && Number(mean) < 100, `${s}: mean ${mean} cm is a centimetre value`);
      }
      // The same overall mean as the REST API, converted to cm (polled ~1 s apart, so loosely).
      const rest = await page.evaluate(() => fetch('/api/v1/stats').then((r) => r.json()));
      const shownFused = Number(await cellNumber(page, '#stats-table td[data-source="fused"][data-stat="mean"]'));
      assert.ok(Math.abs(shownFused - rest.overall.fused.mean * 100) < 0.5 * rest.overall.fused.mean * 100 + 1,
        `shown fused mean ${shownFused} cm agrees with /api/v1/stats ${rest.overall.fused.mean} m`);
      await page.waitForSelector('#points-table tbody tr td[data-source="fused"][data-stat="mean"]', { timeout: 10000 });
      const pointRows = await page.$$eval('#points-table tbody tr', (rows) => rows.length);
      assert.ok(pointRows >= 1, `per-point table has rows (${pointRows})`);
      // A full page at 2x took over 15 s on a machine with a load average of 20: an artifact, not a check.
      await page.screenshot({ path: path.join(ARTIFACTS, 'live.png'), fullPage: true, timeout: 45000 });
    });

    await step('keyboard toggles the fused layer', async () => {
      await page.focus('input[data-layer="fused"]');
      await page.keyboard.press('Space');
      await page.waitForFunction(() => !document.querySelector('input[data-layer="fused"]').checked);
      await sleep(200);
      const off = await canvasColourCount(page, '--c-fused');
      await page.keyboard.press('Space');
      await sleep(200);
      const on = await canvasColourCount(page, '--c-fused');
      assert.ok(off.match < 40, `fused pixels with the layer off: ${off.match}`);
      assert.ok(on.match >= 100, `fused pixels with the layer back on: ${on.match}`);
    });

    await step('no console or page errors while live', () => {
      assert.deepEqual(consoleErrors, []);
    });

    await step('kill the server: the page shows reconnecting', async () => {
      outage = true;
      const killed = await stopServer(server, 'SIGKILL');
      assert.equal(killed.signal, 'SIGKILL');
      await page.waitForSelector('#conn-state[data-state="reconnecting"]', { timeout: 10000 });
      assert.match(await page.textContent('#conn-state'), /reconnecting/);
      // The last known positions stay on the plan but veiled, so they no longer read as live.
      await sleep(200);
      const veiled = await canvasColourCount(page, '--c-fused');
      assert.ok(veiled.match < 40, `no full-strength fused pixels while not live (${veiled.match})`);
      await page.screenshot({ path: path.join(ARTIFACTS, 'reconnecting.png') });
    });

    await step('restart on the same port and database: live again', async () => {
      const port = server.port;
      const before = await page.evaluate(() => ({ n: window.uwbfuse.fixesReceived,
        runs: Object.values(window.uwbfuse.lastFix).map((s) => (s.fused ? s.fused.run : 0)) }));
      // The old socket may linger briefly; retry the bind a few times within the budget.
      for (let attempt = 1; ; attempt++) {
        try {
          server = await startServer({ bin, db, port });
          break;
        } catch (e) {
          if (attempt >= 5) throw e;
          await sleep(500);
        }
      }
      assert.equal(server.port, port, 'same port');
      await page.waitForSelector('#conn-state[data-state="live"]', { timeout: 20000 });
      // The restarted server begins a new run in the same database; the page must follow it
      // (snapshot + REST resync), not keep the old run's positions. A short run may already have
      // ended by the time the backoff lets the page in, so this waits for the snapshot only.
      const oldRun = Math.max(0, ...before.runs);
      await page.waitForFunction(({ n, run }) => window.uwbfuse.fixesReceived > n &&
        Object.values(window.uwbfuse.lastFix).some((s) => s.fused && s.fused.run > run), { n: before.n, run: oldRun },
        { timeout: 15000 });
      outage = false;
      await sleep(1500); // a stats poll and a health poll on the new server
      await page.screenshot({ path: path.join(ARTIFACTS, 'recovered.png'), fullPage: true, timeout: 45000 });
      assert.deepEqual(consoleErrors, [], 'no errors other than failed reconnect attempts');
    });

    await step('phone-width layout has no horizontal overflow', async () => {
      await page.setViewportSize({ width: 390, height: 844 });
      await sleep(300);
      const { scrollW, innerW } = await page.evaluate(() => ({
        scrollW: document.documentElement.scrollWidth, innerW: window.innerWidth }));
      assert.ok(scrollW <= innerW + 1, `page width ${scrollW} px fits the viewport ${innerW} px`);
      const px = await canvasColourCount(page, '--c-fused');
      assert.ok(px.match >= 50, `fused marker still drawn at phone width (${px.match} px)`);
      await page.screenshot({ path: path.join(ARTIFACTS, 'phone.png'), fullPage: true, timeout: 45000 });
    });

    await step('SIGTERM: the server exits with status 0', async () => {
      const r = await stopServer(server, 'SIGTERM', 10000);
      assert.ok(!r.timedOut, `server exits within 10 s of SIGTERM\n${server.tail.join('\n')}`);
      assert.equal(r.code, 0, `exit status (signal ${r.signal})\n${server.tail.join('\n')}`);
    });
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server, 'SIGKILL', 2000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
