// Browser test of the dashboard's rough edges against a real `uwbfuse serve
// --sim paper` in Debian's Chromium, each step a complaint that used to be true:
//   - a finished run looked live (green "live" at 0.0 msg/s) and a long-old fix was drawn as
//     current for the first seconds after a load;
//   - the hover's age and the table's age of one fix differed (receipt vs the server's stamp);
//   - an emptied or non-numeric field was saved as 0 (or a bad arrival time taken as "now");
//   - at 1366 px the editing tables' buttons, at 1920 px the per-point table's EKF columns, were
//     outside the visible table;
//   - History's From/To were local time but the readout UTC, with no zone named;
//   - the System panel kept old values without saying so while the server was down.
// Already covered elsewhere: the token checked when entered (read_token.test.mjs), the slider's
// arrow keys and "Mark arrival ... now" (dashboard_tools.test.mjs), the calibration wording
// (dashboard_tools.test.mjs, on the real calibrate-imu output).
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/rough_edges.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';
import { waitForRunStopped } from './rest_reads.mjs';

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');
const seconds = (text) => { const m = /([\d.]+) s\b/.exec(text); return m ? Number(m[1]) : NaN; };

test('dashboard rough edges: states, one age clock, field refusals, table widths, zone, out-of-date health', { timeout: 180000 }, async (t) => {
  const bin = serverBinary();
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-edges-'));
  const db = path.join(tmp, 't.db');
  let server = null, browser = null;
  const pageErrors = [];
  try {
    // Speed 40: the paper's run is over in a few seconds, so the page meets a finished run.
    server = await startServer({ bin, db, speed: 40 });
    const base = `http://127.0.0.1:${server.port}/`;
    const get = async (p) => (await fetch(`${base}api/v1/${p}`)).json();
    const health = await get('health');
    const runId = health.run.id;
    assert.ok(Number.isInteger(health.now_ts) && Math.abs(health.now_ts - Date.now()) < 5000, 'health carries the server clock');
    assert.equal(health.run.stopped_ts, null, 'the run is going');
    await waitForRunStopped(base, runId, 90000);
    assert.ok((await get('health')).run.stopped_ts > 0, 'health says the run stopped');
    await sleep(4000); // the last fix is now clearly older than the 3 s stale limit

    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
    const context = await browser.newContext({ viewport: { width: 1366, height: 900 }, deviceScaleFactor: 1, timezoneId: 'Asia/Kolkata' });
    const page = await context.newPage();
    page.setDefaultTimeout(15000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    const step = (name, fn) => t.test(name, fn);

    await step('a finished run is not live, and its old fixes are drawn stale from the first frame', async () => {
      await page.goto(base, { waitUntil: 'load' });
      await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live' && window.uwbfuse.planMarkers.length > 0);
      // The first frames after the load: the fixes came from the resync, seconds old.
      const looks = await page.evaluate(() => window.uwbfuse.planMarkers.map((m) => m.look));
      assert.ok(looks.every((l) => l === 'stale'), `old fixes are drawn stale at once: ${looks}`);
      assert.notEqual(await page.getAttribute('#conn-state', 'data-state'), 'live', 'the pill is not "live" with nothing arriving');
      await page.waitForSelector('#conn-state[data-state="finished"]', { timeout: 10000 });
      assert.match(await page.textContent('#conn-state'), /run finished · last fix \d+(\.\d)? s ago/);
      assert.equal((await page.evaluate(() => window.uwbfuse.liveState)).name, 'finished');
    });

    await step('the hover readout and the last-fix table give one fix the same age', async () => {
      await page.evaluate(() => window.scrollTo(0, 0));
      const marker = await page.evaluate(() => window.uwbfuse.planMarkers.find((m) => m.tag === 'T0' && m.source === 'fused'));
      assert.ok(marker, 'T0 fused is on the plan');
      const box = await page.$eval('#plan', (c) => { const r = c.getBoundingClientRect(); return { x: r.left, y: r.top }; });
      await page.mouse.move(box.x + marker.x, box.y + marker.y);
      await page.waitForSelector('#plan-hover:not([hidden])');
      const hover = await page.$eval('#plan-hover', (b) => [...b.children].find((d) => d.firstChild.textContent === 'age').textContent);
      const table = await page.textContent('#fix-table tr[data-tag="T0"][data-source="fused"] td[data-field="age"]');
      const [h, tb] = [seconds(hover), seconds(table)];
      assert.ok(h >= 4, `the hover counts from the fix's stamp, not from the page's receipt: ${hover}`);
      assert.ok(Math.abs(h - tb) <= 1.5, `hover ${hover} and table ${table} agree`);
      assert.match(hover, /stale/);
      await page.mouse.move(0, 0);
    });

    await step('tables fit at 1366 and 1920 px, buttons and every column visible', async () => {
      const tables = ['#fix-table', '#stats-table', '#points-table', '#tag-list', '#anchor-list', '#anchors-edit', '#points-edit', '#delays-in-force'];
      const problems = [];
      for (const width of [1366, 1920]) {
        await page.setViewportSize({ width, height: 900 });
        await sleep(700);
        const out = await page.evaluate((sel) => sel.map((s) => {
          const table = document.querySelector(s);
          const wrap = table.closest('.table-wrap') || table.parentElement;
          const w = wrap.getBoundingClientRect();
          const cells = [...table.querySelectorAll('button, thead th')];
          const outside = cells.filter((e) => {
            const r = e.getBoundingClientRect();
            return r.right > w.right + 1 || r.left < w.left - 1;
          }).map((e) => e.textContent.trim() || e.tagName);
          // Laid out for real (a panel off screen still has its boxes when asked): not a vacuous pass.
          const laidOut = cells.length > 0 && cells.every((e) => e.getBoundingClientRect().width > 0 || e.classList.contains('visually-hidden'));
          return { s, outside, laidOut, scroll: wrap.scrollWidth - wrap.clientWidth };
        }), tables);
        for (const o of out.filter((x) => !x.laidOut)) problems.push(`${width} px: ${o.s} is not laid out`);
        for (const o of out.filter((x) => x.outside.length)) {
          problems.push(`${width} px: ${o.s} has ${o.outside.join(', ')} outside its visible box (scrolls ${o.scroll} px)`);
        }
        await page.screenshot({ path: path.join(ARTIFACTS, `edges-${width}.png`), fullPage: true });
      }
      assert.deepEqual(problems, []);
      await page.setViewportSize({ width: 1366, height: 900 });
    });

    await step('History and every wall-clock time on the page are in the browser zone, named', async () => {
      const zone = await page.evaluate(() => Intl.DateTimeFormat().resolvedOptions().timeZone);
      assert.match(zone, /Asia\/(Kolkata|Calcutta)/);
      const labels = await page.$$eval('#history-form .tz-name', (els) => els.map((e) => e.textContent));
      assert.deepEqual(labels, [`(${zone})`, `(${zone})`], 'From and To say their zone');
      await page.selectOption('#hist-run', String(runId));
      await page.click('#hist-load');
      await page.waitForFunction(() => window.uwbfuse.history.loaded > 0);
      await page.focus('#hist-slider');
      await page.keyboard.press('End');
      const clock = await page.textContent('#hist-clock');
      assert.ok(clock.endsWith(` ${zone}`), `the readout names the zone: ${clock}`);
      const option = await page.$eval(`#hist-run option[value="${runId}"]`, (o) => o.textContent);
      assert.ok(option.includes(zone), `the run list names the zone: ${option}`);
    });

    const createToken = (role) => execFileSync(bin, ['token', 'create', '--role', role, '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
      .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];

    await step('an emptied or non-numeric field is refused beside it and nothing is saved', async () => {
      const token = createToken('admin');
      await page.fill('#admin-token', token);
      await page.click('#token-form button[type="submit"]');
      await page.waitForSelector('#token-state[data-state="accepted"]');
      // A run that takes arrivals, so a refused arrival is the page's doing, not the server's.
      const started = await fetch(`${base}api/v1/runs`, { method: 'POST', headers: { Authorization: `Bearer ${token}`, 'Content-Type': 'application/json' }, body: '{"name":"edges"}' });
      assert.equal(started.status, 201);
      const newRun = (await started.json()).id;
      const errorBeside = (input) => page.$eval(input, (i) => ({
        invalid: i.getAttribute('aria-invalid'),
        text: i.nextElementSibling && i.nextElementSibling.classList.contains('field-error') ? i.nextElementSibling.textContent : null,
        describes: i.nextElementSibling ? i.getAttribute('aria-describedby') === i.nextElementSibling.id : false,
      }));
      const refused = async (button) => {
        await page.evaluate(() => { document.getElementById('admin-status').dataset.ok = ''; });
        await page.click(button);
        await page.waitForFunction(() => document.getElementById('admin-status').dataset.ok !== '');
        assert.equal(await page.getAttribute('#admin-status', 'data-ok'), 'false');
        return page.textContent('#admin-status');
      };

      const anchorsBefore = await get('anchors');
      const ax = '#anchors-edit tbody tr:nth-child(2) td:nth-child(2) input';
      await page.fill(ax, '');
      assert.match(await refused('#anchors-save'), /Save anchors refused: anchor "A1" has no x \(m\).*nothing was saved/);
      const e1 = await errorBeside(ax);
      assert.equal(e1.invalid, 'true');
      assert.match(e1.text, /empty: enter a number in m/);
      assert.ok(e1.describes, 'the field is described by its message');
      await page.fill(ax, String(anchorsBefore.anchors[1].x));
      assert.equal(await page.$(`${ax} + .field-error`), null, 'editing the field clears its message');
      await page.click('#anchor-add');
      assert.match(await refused('#anchors-save'), /has no x, y, z \(m\)/);
      assert.equal(await page.$$eval('#anchors-edit tbody tr:last-child .field-error', (e) => e.length), 3, 'each empty coordinate of the new row is marked');
      assert.deepEqual(await get('anchors'), anchorsBefore, 'no anchor was saved');
      await page.click('#anchors-edit tbody tr:last-child button:has-text("Remove")');

      const pointsBefore = await get('reference-points');
      const py = '#points-edit tr[data-point="1"] td:nth-child(4) input';
      await page.fill(py, '');
      assert.match(await refused('#points-edit tr[data-point="1"] button:has-text("Save")'), /Save point 1 refused: fill in the field marked; nothing was saved/);
      assert.match((await errorBeside(py)).text, /empty/);
      const keptInView = await page.$eval('#points-edit', (table) => {
        const w = table.closest('.table-wrap').getBoundingClientRect();
        return [...table.querySelectorAll('tr[data-point="1"] button')].every((b) => b.getBoundingClientRect().right <= w.right + 1);
      });
      assert.ok(keptInView, 'the message beside the field keeps the row\'s buttons in view');
      await page.fill('#point-new input[name="name"]', 'P99');
      await page.fill('#point-new input[name="x"]', '');
      await page.fill('#point-new input[name="y"]', '');
      assert.match(await refused('#point-new button[type="submit"]'), /Add point refused/);
      assert.match((await errorBeside('#point-new input[name="x"]')).text, /empty/);
      assert.match((await errorBeside('#point-new input[name="y"]')).text, /empty/);
      assert.deepEqual(await get('reference-points'), pointsBefore, 'no point was saved or added');

      await page.fill('#arrival-tag', 'T0');
      await page.fill('#arrival-t', '');
      await page.click('#arrival-t');
      await page.keyboard.type('1e'); // a number field keeps the text but reads it as no number
      assert.match(await refused('#arrival-mark'), /Mark arrival refused: t is no time in s/);
      assert.match((await errorBeside('#arrival-t')).text, /not a number/);
      assert.deepEqual((await get(`runs/${newRun}/arrivals`)).arrivals, [], 'no arrival was marked');
      await page.locator('#admin-title').scrollIntoViewIfNeeded();
      await page.screenshot({ path: path.join(ARTIFACTS, 'edges-fields.png') });
    });

    await step('the System panel says it is out of date while the server is down', async () => {
      assert.equal(await page.isHidden('#health-age'), true, 'current while the server answers');
      await stopServer(server, 'SIGKILL');
      await page.waitForSelector('#health-age:not([hidden])', { timeout: 15000 });
      assert.match(await page.textContent('#health-age'), /^out of date: the server is unreachable; these are the values of \d+(\.\d)? s ago/);
      assert.ok(await page.$eval('#health', (d) => d.classList.contains('out-of-date')));
      assert.match(await page.textContent('#health'), /status/, 'the last values stay, marked');
      await page.locator('#health-title').scrollIntoViewIfNeeded();
      await page.screenshot({ path: path.join(ARTIFACTS, 'edges-health.png') });
    });

    await step('no page errors', () => assert.deepEqual(pageErrors, []));
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server, 'SIGTERM', 5000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
