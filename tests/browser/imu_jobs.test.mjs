// The IMU tools run on the server, from the dashboard (docs/dashboard.md "IMU tools"): against a
// real `uwbfuse serve`, raw recordings are chosen in the page's file inputs and uploaded; the
// progress bar moves through values between 0 and 1 (the polled job's progress, never backwards)
// and the result is drawn by the IMU view: the Allan terms of simulated white gyro noise of known
// density (3 axes, every tau: a job long enough to watch), and the calibration of the imu_tk Xsens
// recording (../shared; skipped without it), whose K and B shown are the CLI's own for the same
// files. Without an admin token the upload is refused with the HTTP status and what to do.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';
import { XSENS, gaussian, writeXsens } from './imu_test_data.mjs';

// Gaussian white noise, `n` rows of 3 rate columns (rad/s), sigma per axis: N = sigma / sqrt(rate).
function whiteRates(n, sigmas, seed = 11) {
  const gauss = gaussian(seed);
  const rows = [];
  for (let i = 0; i < n; i++) rows.push(sigmas.map((sg) => (sg * gauss()).toExponential(6)).join(' '));
  return rows.join('\n') + '\n';
}

test('IMU tools run on the server from the dashboard', { timeout: 240000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-imu-jobs-'));
  const db = path.join(tmp, 'imu.db');
  const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
    .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
  const server = await startServer({ bin, db, speed: 1 });
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const pageErrors = [];
  try {
    const page = await (await browser.newContext({ viewport: { width: 1400, height: 1000 } })).newPage();
    page.setDefaultTimeout(20000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    await page.goto(`http://127.0.0.1:${server.port}/`, { waitUntil: 'load' });
    const jobStatus = () => page.evaluate(() => { const s = document.getElementById('imu-job-status'); return { text: s.textContent, status: s.dataset.status, ok: s.dataset.ok }; });

    const sigmas = [0.01, 0.02, 0.005], rate = 100; // rad/s per sample, Hz
    const rates = path.join(tmp, 'gyro_rates.txt');
    // "all" taus costs N^2/4 steps: 120,000 samples take seconds, so the 250 ms polls see the bar
    // between 0 and 1 however fast the machine (40,000 could finish inside one poll).
    fs.writeFileSync(rates, whiteRates(120000, sigmas));

    await t.test('without a token the upload is refused, saying what to do', async () => {
      await page.setInputFiles('#imu-run-rates', rates);
      await page.fill('#imu-run-rate', String(rate));
      await page.click('#imu-run-allan');
      await page.waitForFunction(() => document.getElementById('imu-job-status').dataset.status === '401');
      assert.match((await jobStatus()).text, /^Run Allan analysis refused \(HTTP 401\): .*enter an admin token/);
    });

    await page.fill('#admin-token', admin);
    await page.click('#token-form button[type="submit"]');

    await t.test('Allan: the progress bar moves, the terms of the simulated noise are shown', async () => {
      await page.selectOption('#imu-run-taus', 'all');
      await page.click('#imu-run-allan');
      await page.waitForFunction(() => window.uwbfuse.imuJobs.job && window.uwbfuse.imuJobs.job.state === 'done', null, { timeout: 120000 });
      const snap = await page.evaluate(() => window.uwbfuse.imuJobs);
      const between = snap.progressSeen.filter((p) => p > 0 && p < 1);
      assert.ok(between.length >= 1, `the bar showed progress between 0 and 1 (${JSON.stringify(snap.progressSeen)})`);
      assert.deepEqual(snap.progressSeen, [...snap.progressSeen].sort((a, b) => a - b), 'the bar never went back');
      assert.equal(await page.$eval('#imu-job-progress', (p) => p.value), 1);
      assert.match((await jobStatus()).text, /^Run Allan analysis: job \d+ done in [\d.]+ s; the result is shown below/);
      for (let a = 0; a < 3; a++) {
        const shown = Number(await page.textContent(`#allan-terms tr[data-term="angle_random_walk"] td[data-axis="${a + 1}"]`));
        const truth = (sigmas[a] / Math.sqrt(rate)) * (180 / Math.PI) * 60; // rad/sqrt(s) -> deg/sqrt(h)
        assert.ok(Math.abs(shown / truth - 1) < 0.1, `axis ${a + 1}: ${shown} vs simulated ${truth.toFixed(4)} deg/sqrt(h)`);
      }
      const series = Number(await page.getAttribute('#allan-chart', 'data-series'));
      assert.ok(series >= 6, `3 curves and their fitted lines drawn (${series} series)`);
    });

    await t.test('a file with a malformed line is refused, naming the line', async () => {
      const bad = path.join(tmp, 'bad.txt');
      fs.writeFileSync(bad, '0.1 0.2\n0.2 0.1\n0.3 zero\n');
      await page.setInputFiles('#imu-run-rates', bad);
      await page.click('#imu-run-allan');
      await page.waitForFunction(() => document.getElementById('imu-job-status').dataset.status === '400');
      assert.match((await jobStatus()).text, /rates \(bad\.txt\): line 3: expected numbers/);
    });

    await t.test('calibration of the imu_tk Xsens recording: the CLI\u2019s K and B, shown', { skip: fs.existsSync(XSENS) ? false : `${XSENS} is missing` }, async () => {
      const { acc, gyro } = writeXsens(tmp);
      const out = path.join(tmp, 'calib');
      execFileSync(bin, ['calibrate-imu', '--acc', acc, '--gyro', gyro, '--out-dir', out], { stdio: 'pipe', timeout: 60000 });
      const cli = JSON.parse(fs.readFileSync(path.join(out, 'calibration.json'), 'utf8'));
      await page.setInputFiles('#imu-run-acc', acc);
      await page.setInputFiles('#imu-run-gyro', gyro);
      await page.click('#imu-run-calib');
      await page.waitForFunction(() => window.uwbfuse.imuJobs.job && window.uwbfuse.imuJobs.job.kind === 'calibration' &&
        window.uwbfuse.imuJobs.job.state === 'done', null, { timeout: 120000 });
      const snap = await page.evaluate(() => window.uwbfuse.imuJobs);
      // The Xsens calibration takes well under the 250 ms poll on this machine, so only its end
      // is certain to be seen (the Allan job above shows the bar moving).
      assert.equal(snap.progressSeen.at(-1), 1, `the bar ends full (${JSON.stringify(snap.progressSeen)})`);
      assert.match(await page.textContent('#imu-job-text'), /^done: done \(100 %\)$/);
      const kCells = await page.$$eval('#calib-acc-K td', (tds) => tds.map((td) => Number(td.textContent)));
      cli.acc.K.flat().forEach((v, i) => assert.ok(Math.abs(kCells[i] - v) <= 1e-5 * Math.max(1, Math.abs(v)), `acc K[${i}] ${kCells[i]} vs the CLI's ${v}`));
      const bCells = await page.$$eval('#calib-gyro-B td', (tds) => tds.map((td) => Number(td.textContent)));
      cli.gyro.B.forEach((v, i) => assert.ok(Math.abs(bCells[i] - v) <= 1e-5 * Math.max(1, Math.abs(v)), `gyro B[${i}] ${bCells[i]} vs ${v}`));
    });
    assert.deepEqual(pageErrors, []);
  } finally {
    await browser.close().catch(() => {});
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
