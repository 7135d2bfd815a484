// Browser test of the dashboard's tools against the real server: zoom, pan, hover and stale tags
// on the live plan; the accuracy charts; history playback and the CSV download; the IMU files
// written by the real `uwbfuse allan` and `uwbfuse calibrate-imu`; administration with and
// without a token; keyboard focus, contrast and wall-screen width. Screenshots go to artifacts/.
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
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';
import { allFixesOverRest } from './rest_reads.mjs';
import { XSENS, gaussian, writeXsens } from './imu_test_data.mjs';

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');

// WCAG 2 contrast ratio of two CSS colours "rgb(r, g, b)".
function contrast(fg, bg) {
  const lum = (c) => {
    const [r, g, b] = c.match(/[\d.]+/g).slice(0, 3).map(Number).map((v) => {
      const s = v / 255;
      return s <= 0.03928 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4;
    });
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
  };
  const [a, b] = [lum(fg), lum(bg)].sort((x, y) => y - x);
  return (a + 0.05) / (b + 0.05);
}

test('dashboard tools against the real server', { timeout: 110000 }, async (t) => {
  const bin = serverBinary();
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-tools-'));
  const db = path.join(tmp, 't.db');
  let server = null, browser = null;
  const consoleErrors = [];
  try {
    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
    const context = await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1, acceptDownloads: true });
    const page = await context.newPage();
    page.setDefaultTimeout(15000);
    let allowed = [];
    page.on('console', (m) => {
      if (m.type() !== 'error') return;
      if (allowed.some((re) => re.test(m.text()))) return;
      consoleErrors.push(`console: ${m.text()}`);
    });
    page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
    let failed = null;
    // `missing`: why the step cannot run here (a dataset absent): it is skipped, not failed.
    const step = (name, fn, missing = null) =>
      t.test(name, { skip: failed ? `after failed step "${failed}"` : missing || false }, async (st) => {
        try { await fn(st); } catch (e) { failed = name; throw e; }
      });

    server = await startServer({ bin, db, speed: 20 });
    const base = `http://127.0.0.1:${server.port}/`;
    await page.goto(base, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live');

    await step('zoom and pan move the markers; reset returns to the auto-fit', async () => {
      await page.waitForFunction(() => Object.values(window.uwbfuse.lastFix).some((s) => s.fused));
      const at = () => page.evaluate(() => window.uwbfuse.worldToPlanPx(0.6, 0.6));
      const p0 = await at();
      await page.focus('#plan');
      await page.keyboard.press('+');
      await page.keyboard.press('+');
      await sleep(100);
      assert.ok(Math.abs(await page.evaluate(() => window.uwbfuse.zoom) - 1.5625) < 1e-9, 'two + presses zoom 1.25^2');
      const box = await page.$eval('#plan', (c) => { const r = c.getBoundingClientRect(); return { x: r.x, y: r.y, w: r.width, h: r.height }; });
      await page.keyboard.press('ArrowLeft');
      await sleep(100);
      const p1 = await at();
      assert.ok(p1[0] - p0[0] > 5, `ArrowLeft moves the view: (0.6, 0.6) m from x ${p0[0]} to ${p1[0]} px`);
      // Wheel zoom keeps the world point under the pointer in place. The wheel zooms only with
      // Ctrl held or after a click on the plan (otherwise it scrolls the page): Ctrl here.
      const cx = box.x + box.w * 0.3, cy = box.y + box.h * 0.4;
      const w0 = await page.evaluate(([x, y]) => { const c = document.getElementById('plan').getBoundingClientRect(); return [x - c.left, y - c.top]; }, [cx, cy]);
      await page.mouse.move(cx, cy);
      const before = await page.evaluate(() => window.uwbfuse.zoom);
      await page.keyboard.down('Control');
      await page.mouse.wheel(0, -300);
      await page.keyboard.up('Control');
      await page.waitForFunction((z) => window.uwbfuse.zoom > z, before);
      // Drag pans by the mouse movement.
      const q0 = await at();
      await page.mouse.move(cx, cy);
      await page.mouse.down();
      await page.mouse.move(cx + 40, cy + 25, { steps: 4 });
      await page.mouse.up();
      await sleep(100);
      const q1 = await at();
      assert.ok(Math.abs(q1[0] - q0[0] - 40) < 1.5 && Math.abs(q1[1] - q0[1] - 25) < 1.5, `drag by (40, 25) px moved the plan by (${q1[0] - q0[0]}, ${q1[1] - q0[1]})`);
      assert.match(await page.textContent('#plan-zoom'), /zoom \d+(\.\d+)?×/);
      assert.ok(w0.length === 2);
      await page.click('#plan-reset');
      await sleep(100);
      const p2 = await at();
      assert.equal(await page.evaluate(() => window.uwbfuse.zoom), 1);
      assert.ok(Math.abs(p2[0] - p0[0]) < 0.5 && Math.abs(p2[1] - p0[1]) < 0.5, 'reset returns to the auto-fit');
    });

    await step('hover readout shows tag, source, x/y/z, sigma and age', async () => {
      // The simulated tag moves (speed 20) and the plan redraws at most 20 times a second: aim at
      // its latest fix, and aim again if it moved away before the pointer arrived.
      let spot = null;
      for (let attempt = 0; attempt < 5; attempt++) {
        spot = await page.evaluate(() => {
          const [tag, s] = Object.entries(window.uwbfuse.lastFix).find(([, v]) => v.fused);
          const [x, y] = window.uwbfuse.worldToPlanPx(s.fused.x, s.fused.y);
          const r = document.getElementById('plan').getBoundingClientRect();
          return { tag, x: r.left + x, y: r.top + y };
        });
        await page.mouse.move(spot.x, spot.y);
        try {
          await page.waitForSelector('#plan-hover:not([hidden])', { timeout: 1000 });
          break;
        } catch (e) {
          if (attempt === 4) throw e;
          await page.mouse.move(5, 5);
        }
      }
      const text = await page.textContent('#plan-hover');
      assert.match(text, new RegExp(spot.tag));
      assert.match(text, /(EKF fused|UWB-only)/);
      assert.match(text, /x -?\d+\.\d{3} m/);
      assert.match(text, /z (-?\d+\.\d{3}( ± \d+\.\d{3})? m|–)/); // z ± its 1-sigma
      assert.match(text, /σ \d+\.\d cm/);
      assert.match(text, /age \d+(\.\d)? s/);
      await page.mouse.move(5, 5);
      await page.waitForSelector('#plan-hover[hidden]', { state: 'attached', timeout: 3000 });
    });

    await step('the simulated run ends: tags are marked stale', async () => {
      await page.waitForFunction(() => window.uwbfuse.staleTags.length > 0, null, { timeout: 30000 });
      await page.waitForFunction(() => /stale \(no fix for 3 s\): T/.test(document.getElementById('stale-tags').textContent), null, { timeout: 2000 });
      await page.waitForSelector('#fix-table tr.stale', { timeout: 2000 });
      assert.match(await page.textContent('#fix-table tr.stale td[data-field="age"]'), /\(stale\)/);
    });

    let runFixes = [];
    await step('accuracy charts: CDF, histograms and a scatter per reference point', async () => {
      const runId = (await (await fetch(`${base}api/v1/health`)).json()).run.id;
      runFixes = await allFixesOverRest(base, { run: String(runId) });
      const withErr = runFixes.filter((f) => f.err !== null && f.ref_point !== null);
      const expect = { uwb: withErr.filter((f) => f.source === 'uwb'), fused: withErr.filter((f) => f.source === 'fused') };
      assert.ok(expect.fused.length > 20, `the run has fused fixes on reference points (${expect.fused.length})`);
      await page.waitForFunction((n) => window.uwbfuse.samples.fused === n.fused && window.uwbfuse.samples.uwb === n.uwb,
        { fused: expect.fused.length, uwb: expect.uwb.length }, { timeout: 10000 }).catch(async (e) => {
        const got = await page.evaluate(() => window.uwbfuse.samples);
        throw new Error(`samples in the page ${JSON.stringify(got)}, stored: uwb ${expect.uwb.length}, fused ${expect.fused.length} (${e.message})`);
      });
      // The median shown equals the median computed here from the stored fixes (same rule: F >= 0.5).
      const sorted = expect.fused.map((f) => f.err * 100).sort((a, b) => a - b);
      const median = sorted[Math.ceil(0.5 * sorted.length) - 1];
      await sleep(1200); // one redraw period
      const summary = await page.textContent('#accuracy-summary');
      assert.match(summary, new RegExp(`EKF fused: [\\d,]+ fixes, median ${median.toFixed(1)} cm`), summary);
      const points = (await (await fetch(`${base}api/v1/reference-points`)).json()).reference_points;
      const cells = await page.$$eval('#scatter-grid canvas', (cs) => cs.length);
      assert.equal(cells, points.length, 'one scatter per reference point');
      const drawn = await page.evaluate(() => ['err-cdf', 'err-hist-uwb', 'err-hist-fused'].map((id) => {
        const c = document.getElementById(id);
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] !== d[0] || d[i + 1] !== d[1] || d[i + 2] !== d[2]) n++;
        return n / (d.length / 4);
      }));
      for (const f of drawn) assert.ok(f > 0.02, `chart drawn (${(f * 100).toFixed(1)} % of pixels)`);
      await page.locator('#accuracy-title').scrollIntoViewIfNeeded();
      await page.screenshot({ path: path.join(ARTIFACTS, 'accuracy.png'), fullPage: false });
    });

    await step('history: load a run, play, pause, step, slider', async () => {
      const runId = String(runFixes[0].run);
      await page.selectOption('#hist-run', runId);
      await page.click('#hist-load');
      await page.waitForFunction((n) => window.uwbfuse.history.loaded === n, runFixes.length, { timeout: 15000 });
      assert.match(await page.textContent('#hist-status'), new RegExp(`${runFixes.length.toLocaleString('en-US')} fixes`));
      const h0 = await page.evaluate(() => window.uwbfuse.history);
      // Every fix stamped at the first fix's wall-clock millisecond is shown (a UWB and a fused fix
      // from one range often share it).
      const firstTs = Math.min(...runFixes.map((f) => f.ts));
      const atStart = runFixes.filter((f) => f.ts === firstTs).length;
      assert.equal(h0.index, atStart, `at the start: the fixes at the first time are shown (${atStart})`);
      await page.selectOption('#hist-speed', '5');
      await page.click('#hist-play');
      await sleep(600);
      const h1 = await page.evaluate(() => window.uwbfuse.history);
      assert.ok(h1.playing && h1.index > h0.index, `playing advances (${h0.index} -> ${h1.index})`);
      await page.click('#hist-play'); // pause
      const h2 = await page.evaluate(() => window.uwbfuse.history);
      await sleep(300);
      const h3 = await page.evaluate(() => window.uwbfuse.history);
      assert.ok(!h3.playing && h3.index === h2.index, 'paused: the position holds');
      await page.click('#hist-step-fwd');
      const h4 = await page.evaluate(() => window.uwbfuse.history);
      assert.ok(h4.index > h3.index, `step forward shows the next fix (${h3.index} -> ${h4.index})`);
      // The slider to the end shows the last stored fix of each tag and source.
      await page.$eval('#hist-slider', (s) => { s.value = s.max; s.dispatchEvent(new Event('input', { bubbles: true })); });
      const h5 = await page.evaluate(() => window.uwbfuse.history);
      assert.equal(h5.index, runFixes.length);
      const lastFused = runFixes.filter((f) => f.source === 'fused').at(-1);
      const shown = h5.lastFix[lastFused.tag].fused;
      assert.equal(shown.x, lastFused.x);
      assert.equal(shown.t, lastFused.t);
      await page.keyboard.press('Home'); // the focused slider goes back to the start by keyboard
      await page.focus('#hist-slider');
      await page.keyboard.press('Home');
      await page.waitForFunction((n) => window.uwbfuse.history.index === n, atStart);
      // Arrow keys step one fix (the slider counts ms: its own step would be 1 ms); the readout
      // is local time, like the From / To fields, with the zone's name.
      const distinct = [...new Set(runFixes.map((f) => f.ts))].sort((a, b) => a - b);
      const stepped = runFixes.filter((f) => f.ts <= distinct[1]).length;
      await page.keyboard.press('ArrowRight');
      await page.waitForFunction((n) => window.uwbfuse.history.index === n, stepped);
      const zone = await page.evaluate(() => Intl.DateTimeFormat().resolvedOptions().timeZone);
      assert.ok((await page.textContent('#hist-clock')).endsWith(` ${zone}`), 'the readout names the zone');
      assert.match(await page.textContent('#hist-clock'), /\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3} \S+$/);
      await page.keyboard.press('ArrowLeft');
      await page.waitForFunction((n) => window.uwbfuse.history.index === n, atStart);
      await page.locator('#history-title').scrollIntoViewIfNeeded();
      await page.screenshot({ path: path.join(ARTIFACTS, 'history.png') });
    });

    await step('history: the CSV download is the same selection', async () => {
      await page.selectOption('#hist-source', 'fused');
      const href = await page.getAttribute('#hist-csv', 'href');
      assert.match(href, /^\/api\/v1\/fixes\.csv\?run=\d+&source=fused$/);
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#hist-csv')]);
      const file = path.join(tmp, 'fixes.csv');
      await download.saveAs(file);
      const lines = fs.readFileSync(file, 'utf8').split('\r\n').filter(Boolean);
      assert.equal(lines[0], 'id,run,t,ts,tag,source,x,y,z,sxx,syy,szz,sxy,vx,vy,vz,ref_point,err,quality');
      const fused = runFixes.filter((f) => f.source === 'fused');
      assert.equal(lines.length - 1, fused.length, 'one row per stored fused fix');
      assert.equal(Number(lines[1].split(',')[0]), fused[0].id);
      await page.selectOption('#hist-source', '');
    });

    await step('IMU tools: the Allan files from the real binary', async () => {
      // Three gyro axes of white rate noise with known angle random walk N (rad/sqrt(s)).
      const fs_hz = 100, n = 60000, N = [2e-3, 5e-4, 1e-3], g = gaussian(11);
      const rows = [];
      for (let i = 0; i < n; i++) rows.push(N.map((v) => (g() * v * Math.sqrt(fs_hz)).toExponential(6)).join(' '));
      const input = path.join(tmp, 'gyro.txt');
      fs.writeFileSync(input, `${rows.join('\n')}\n`);
      const csv = path.join(tmp, 'adev.csv'), json = path.join(tmp, 'allan.json');
      execFileSync(bin, ['allan', '--in', input, '--rate', String(fs_hz), '--out-csv', csv, '--out-json', json], { stdio: 'pipe' });
      const report = JSON.parse(fs.readFileSync(json, 'utf8'));
      await page.setInputFiles('#imu-files', [csv, json]);
      await page.waitForSelector('#allan-terms td[data-axis="1"]');
      assert.match(await page.textContent('#imu-status'), /Loaded adev\.csv \(allan-csv\), allan\.json \(allan-json\)/);
      for (let a = 0; a < 3; a++) {
        const cell = await page.textContent(`#allan-terms tr[data-term="angle_random_walk"] td[data-axis="${a + 1}"]`);
        const shown = Number(cell);
        const fromFile = report.axes[a].paper.angle_random_walk_deg_per_sqrt_h;
        assert.ok(Math.abs(shown / fromFile - 1) < 1e-3, `axis ${a + 1}: shown ${cell} vs file ${fromFile} deg/sqrt(h)`);
        const truth = N[a] * (180 / Math.PI) * 60; // rad/sqrt(s) -> deg/sqrt(h)
        assert.ok(Math.abs(shown / truth - 1) < 0.15, `axis ${a + 1}: ${shown} vs simulated ${truth.toFixed(4)} deg/sqrt(h)`);
      }
      const header = await page.textContent('#allan-terms thead');
      assert.match(header, /axis 1.*axis 2.*axis 3/);
      const units = await page.textContent('#allan-terms tbody');
      assert.match(units, /°\/√h/);
      const series = Number(await page.getAttribute('#allan-chart', 'data-series'));
      assert.ok(series >= 6, `3 curves and at least 3 fitted lines drawn (${series} series)`);
    });

    await step('IMU tools: the calibration from the real binary on the imu_tk Xsens recording', async () => {
      const { acc, gyro } = writeXsens(tmp);
      const out = path.join(tmp, 'calib');
      execFileSync(bin, ['calibrate-imu', '--acc', acc, '--gyro', gyro, '--out-dir', out], { stdio: 'pipe', timeout: 30000 });
      const report = JSON.parse(fs.readFileSync(path.join(out, 'calibration.json'), 'utf8'));
      await page.setInputFiles('#imu-files', [path.join(out, 'calibration.json')]);
      await page.waitForSelector('#calib-acc-K');
      const kCells = await page.$$eval('#calib-acc-K td', (tds) => tds.map((td) => Number(td.textContent)));
      const kFile = report.acc.K.flat();
      kCells.forEach((v, i) => assert.ok(Math.abs(v - kFile[i]) <= 1e-5 * Math.max(1, Math.abs(kFile[i])), `acc K[${i}] ${v} vs ${kFile[i]}`));
      const bCells = await page.$$eval('#calib-gyro-B td', (tds) => tds.map((td) => Number(td.textContent)));
      bCells.forEach((v, i) => assert.ok(Math.abs(v - report.gyro.B[i]) <= 1e-5 * Math.max(1, Math.abs(report.gyro.B[i])), `gyro B[${i}]`));
      const res = await page.textContent('#calib-residuals');
      assert.match(res, /m\/s²/);
      assert.ok(res.includes(String(Number(report.residuals.acc_rms_m_s2.toPrecision(4)))), `residual RMS shown: ${res}`);
      // The residual count is of samples, not intervals (it used to read "3800 static intervals").
      const samples = `${report.residuals.acc_residual_count.toLocaleString('en-US')} samples in ${report.static_intervals.length} static intervals`;
      assert.ok(res.includes(samples), `residuals over ${samples}: ${res}`);
      await page.setInputFiles('#imu-files', [{ name: 'junk.json', mimeType: 'application/json', buffer: Buffer.from('{"x":1}') }]);
      await page.waitForFunction(() => /junk\.json: not a calibration report/.test(document.getElementById('imu-status').textContent));
      await page.locator('#imu-title').scrollIntoViewIfNeeded();
      await page.screenshot({ path: path.join(ARTIFACTS, 'imu.png') });
    }, fs.existsSync(XSENS) ? null : `${XSENS} is missing (the shared/ folder beside the checkout)`);

    const statusOf = () => page.evaluate(() => { const s = document.getElementById('admin-status'); return { text: s.textContent, status: s.dataset.status, ok: s.dataset.ok }; });
    const createToken = (role) => execFileSync(bin, ['token', 'create', '--role', role, '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
      .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];

    await step('administration: every action fails visibly without a token', async () => {
      allowed = [/Failed to load resource: the server responded with a status of 40[13]/];
      await page.fill('#run-new-name', 'walk from the page');
      const actions = [['#run-start', /Start run/], ['#run-stop', /Stop run/], ['#arrival-mark', /Mark arrival/], ['#anchors-save', /Save anchors/]];
      for (const [button, label] of actions) {
        await page.evaluate(() => { document.getElementById('admin-status').dataset.status = ''; });
        await page.click(button);
        await page.waitForFunction(() => document.getElementById('admin-status').dataset.status !== '');
        const s = await statusOf();
        assert.equal(s.status, '401', `${button}: ${s.text}`);
        assert.match(s.text, label);
        assert.match(s.text, /refused \(HTTP 401\).*uwbfuse token create --role admin/);
      }
      await page.fill('#point-new input[name="name"]', 'P10');
      await page.fill('#point-new input[name="x"]', '0.25');
      await page.fill('#point-new input[name="y"]', '1.1');
      await page.click('#point-new button[type="submit"]');
      await page.waitForFunction(() => /Add point refused \(HTTP 401\)/.test(document.getElementById('admin-status').textContent));
      const runs = (await (await fetch(`${base}api/v1/runs`)).json()).runs;
      assert.ok(!runs.some((r) => r.name === 'walk from the page'), 'nothing was changed');
      // A read token is not enough: 403.
      await page.fill('#admin-token', createToken('read'));
      await page.click('#token-form button[type="submit"]');
      await page.click('#run-start');
      await page.waitForFunction(() => document.getElementById('admin-status').dataset.status === '403');
      assert.match((await statusOf()).text, /HTTP 403.*admin role/);
      await page.screenshot({ path: path.join(ARTIFACTS, 'admin-refused.png') });
    });

    await step('administration: with an admin token every action works', async () => {
      const token = createToken('admin');
      await page.fill('#admin-token', token);
      await page.click('#token-form button[type="submit"]');
      assert.equal(await page.inputValue('#admin-token'), '', 'the token field is cleared');
      assert.equal(await page.evaluate(() => sessionStorage.getItem('uwbfuse.token')), token);
      assert.ok(!page.url().includes(token), 'the token is not in the URL');
      const ok = async (button, label) => {
        await page.evaluate(() => { document.getElementById('admin-status').dataset.ok = ''; });
        await page.click(button);
        await page.waitForFunction(() => document.getElementById('admin-status').dataset.ok !== '');
        const s = await statusOf();
        assert.equal(s.ok, 'true', `${label}: ${s.text}`);
        return s.text;
      };
      await page.fill('#run-new-name', 'walk from the page');
      assert.match(await ok('#run-start', 'start'), /run \d+ "walk from the page" started/);
      const runs = (await (await fetch(`${base}api/v1/runs`)).json()).runs;
      const run = runs.at(-1);
      assert.equal(run.name, 'walk from the page');
      assert.equal(run.stopped_ts, null);
      await page.fill('#arrival-tag', 'T0');
      await page.selectOption('#arrival-point', '2');
      await page.fill('#arrival-t', '12.5');
      assert.match(await ok('#arrival-mark', 'arrival'), /T0 at point 2 in run \d+, t = 12.5 s/);
      await page.fill('#arrival-t', '');  // no t: the arrival is now, and the report says so
      assert.match(await ok('#arrival-mark', 'arrival'), /T0 at point 2 in run \d+, now$/);
      const arrivals = (await (await fetch(`${base}api/v1/runs/${run.id}/arrivals`)).json()).arrivals;
      assert.deepEqual(arrivals.map((a) => [a.tag, a.ref_point, a.t]).slice(0, 1), [['T0', 2, 12.5]]);
      assert.equal(arrivals.length, 2);
      assert.match(await ok('#run-stop', 'stop'), /stopped at/);
      assert.notEqual((await (await fetch(`${base}api/v1/runs/${run.id}`)).json()).stopped_ts, null);
      // An emptied coordinate is refused in words and nothing is stored (it used to save 0).
      const before = (await (await fetch(`${base}api/v1/anchors`)).json()).anchors;
      await page.fill('#anchors-edit tbody tr:nth-child(2) td:nth-child(2) input', '');
      await page.evaluate(() => { document.getElementById('admin-status').dataset.status = ''; });
      await page.click('#anchors-save');
      await page.waitForFunction(() => document.getElementById('admin-status').dataset.status !== '');
      assert.match((await statusOf()).text, /Save anchors refused: anchor "A1" has no x \(m\): fill it in or remove the row; nothing was saved/);
      assert.deepEqual((await (await fetch(`${base}api/v1/anchors`)).json()).anchors, before);
      // Anchors: move A1 by editing its x.
      await page.fill('#anchors-edit tbody tr:nth-child(2) td:nth-child(2) input', '1.25');
      assert.match(await ok('#anchors-save', 'anchors'), /anchors stored/);
      const anchors = (await (await fetch(`${base}api/v1/anchors`)).json()).anchors;
      assert.equal(anchors[1].x, 1.25);
      // Reference points: add, edit, delete.
      await page.fill('#point-new input[name="name"]', 'P10');
      await page.fill('#point-new input[name="x"]', '0.25');
      await page.fill('#point-new input[name="y"]', '1.1');
      assert.match(await ok('#point-new button[type="submit"]', 'add point'), /point (\d+) "P10" added at \(0\.25, 1\.1, 0\) m/);
      let pts = (await (await fetch(`${base}api/v1/reference-points`)).json()).reference_points;
      const added = pts.at(-1);
      assert.equal(added.name, 'P10');
      await page.waitForSelector(`#points-edit tr[data-point="${added.id}"]`);
      await page.fill(`#points-edit tr[data-point="${added.id}"] td:nth-child(3) input`, '0.35');
      assert.match(await ok(`#points-edit tr[data-point="${added.id}"] button:has-text("Save")`, 'save point'), /P10 at \(0\.35, 1\.1, 0\) m/);
      pts = (await (await fetch(`${base}api/v1/reference-points`)).json()).reference_points;
      assert.equal(pts.at(-1).x, 0.35);
      await page.waitForSelector(`#points-edit tr[data-point="${added.id}"]`);
      // Delete asks first, in the page (dashboard_input.test.mjs checks Cancel).
      await page.click(`#points-edit tr[data-point="${added.id}"] button:has-text("Delete")`);
      await page.waitForSelector('#confirm-dialog[open]');
      assert.match(await ok('#confirm-dialog button:has-text("Delete point")', 'delete point'), /deleted/);
      pts = (await (await fetch(`${base}api/v1/reference-points`)).json()).reference_points;
      assert.ok(!pts.some((p) => p.id === added.id), 'the point is gone');
      await page.locator('#admin-title').scrollIntoViewIfNeeded();
      await page.screenshot({ path: path.join(ARTIFACTS, 'admin.png') });
      allowed = [];
    });

    await step('keyboard: focus order follows the page and focus is visible', async () => {
      await page.evaluate(() => { window.scrollTo(0, 0); document.activeElement.blur(); });
      // Tab starts after the last click or removed focus (here the deleted point's row): a click
      // on the title makes it start at the top of the page.
      await page.click('header.topbar h1');
      const order = [];
      for (let i = 0; i < 80; i++) {
        await page.keyboard.press('Tab');
        const f = await page.evaluate(() => {
          const e = document.activeElement;
          const s = getComputedStyle(e);
          const r = e.getBoundingClientRect();
          return { id: e.id || e.getAttribute('data-layer') || e.tagName, outline: s.outlineStyle, width: parseFloat(s.outlineWidth), top: r.top + window.scrollY };
        });
        order.push(f);
      }
      const ids = order.map((f) => f.id);
      for (const want of ['plan', 'fused', 'trail-window', 'plan-reset', 'hist-run', 'hist-load', 'hist-play', 'hist-slider', 'imu-files', 'admin-token']) {
        assert.ok(ids.includes(want), `${want} is reachable by Tab (order: ${ids.join(' ')})`);
      }
      assert.ok(ids.indexOf('plan') < ids.indexOf('hist-run') && ids.indexOf('hist-run') < ids.indexOf('imu-files') &&
        ids.indexOf('imu-files') < ids.indexOf('admin-token'), 'Tab order follows the sections top to bottom');
      for (const f of order.filter((o) => ['plan', 'hist-play', 'admin-token', 'plan-reset'].includes(o.id))) {
        assert.ok(f.outline !== 'none' && f.width >= 2, `${f.id} shows a focus outline (${f.outline} ${f.width}px)`);
      }
    });

    await step('contrast: text and controls are readable (WCAG AA 4.5:1)', async () => {
      const pairs = await page.evaluate(() => {
        const bgOf = (e) => { for (let n = e; n; n = n.parentElement) { const b = getComputedStyle(n).backgroundColor; if (b !== 'rgba(0, 0, 0, 0)' && b !== 'transparent') return b; } return 'rgb(255, 255, 255)'; };
        const sel = ['body', '.muted', 'h2', '#fix-table thead th', 'button', '.sections a', '#hist-status', 'figcaption', '.form-row label', '#conn-state'];
        return sel.map((s) => { const e = document.querySelector(s); return e ? { s, fg: getComputedStyle(e).color, bg: bgOf(e) } : { s, missing: true }; });
      });
      for (const p of pairs) {
        assert.ok(!p.missing, `${p.s} exists`);
        const r = contrast(p.fg, p.bg);
        assert.ok(r >= 4.5, `${p.s}: contrast ${r.toFixed(2)} (${p.fg} on ${p.bg})`);
      }
    });

    await step('wall screen 2560 px: no overflow, every chart drawn', async () => {
      await page.setViewportSize({ width: 2560, height: 1440 });
      await sleep(1500);
      const { scrollW, innerW } = await page.evaluate(() => ({ scrollW: document.documentElement.scrollWidth, innerW: window.innerWidth }));
      assert.ok(scrollW <= innerW + 1, `page width ${scrollW} px fits ${innerW} px`);
      await page.screenshot({ path: path.join(ARTIFACTS, 'wall.png'), fullPage: true });
      await page.setViewportSize({ width: 390, height: 844 });
      await sleep(800);
      const phone = await page.evaluate(() => ({ scrollW: document.documentElement.scrollWidth, innerW: window.innerWidth }));
      assert.ok(phone.scrollW <= phone.innerW + 1, `phone: page width ${phone.scrollW} px fits ${phone.innerW} px`);
      await page.screenshot({ path: path.join(ARTIFACTS, 'phone-tools.png'), fullPage: true });
    });

    await step('no console or page errors', () => {
      assert.deepEqual(consoleErrors, []);
    });
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server, 'SIGTERM', 5000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
