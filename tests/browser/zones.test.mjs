// Browser test of the zones panel (docs/dashboard.md, "Zones") against a real `serve --sim paper`
// (1x): with an admin token a zone is named, drawn by clicking four corners on the live plan,
// finished and saved — stored as clicked (GET /api/v1/zones), listed, and drawn in its colour on
// the plan. The simulated tag then walks through it: the row's occupants show T0 from the stream's
// enter event and empty again after the exit, and the tag list's zone column names the zone while
// T0 is in it; a page opened while T0 is inside knows it from GET /api/v1/zones alone; the events
// the page saw are the stored ones (GET /api/v1/zone-events), each decided by a stored fused fix
// after a dwell of fixes on the new side (GET /api/v1/fixes), and the panel's download saves them
// as CSV named by zone and time. Delete + Save removes the zone; without a token Save is refused
// (401, what to do).
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/zones.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';
import { allFixesOverRest } from './rest_reads.mjs';

// The paper path's left column (stops (0.3, 0.9) and (0.3, 0.6), 15 s each): m.
const CORNERS = [[0.15, 0.45], [0.45, 0.45], [0.45, 1.05], [0.15, 1.05]];
const ZONE_RGB = [0xcc, 0x79, 0xa7]; // zone_layer.js's first colour

test('zones: draw, save, occupants from live events, reload, delete', { timeout: 180000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-zones-'));
  const db = path.join(tmp, 'u.db');
  const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { encoding: 'utf8' }).trim().split('\n').pop().trim();
  // Real time: the tag is in the column from about 38 s to 75 s after the start (the run's clock),
  // time enough for two pages to load and a zone to be drawn on a loaded machine; the refusal
  // without a token is checked last, after the walk.
  const server = await startServer({ bin, db, speed: 1 });
  const base = `http://127.0.0.1:${server.port}`;
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const pageErrors = [];
  const open = async (query = '') => {
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 1000 } })).newPage();
    page.setDefaultTimeout(20000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    await page.goto(`${base}/${query}`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse.connection === 'live' && window.uwbfuse.worldToPlanPx(0, 0) !== null);
    return page;
  };
  const clickWorld = async (page, x, y) => {
    await page.locator('#plan').scrollIntoViewIfNeeded();
    const [px, py] = await page.evaluate(([wx, wy]) => window.uwbfuse.worldToPlanPx(wx, wy), [x, y]);
    const box = await page.locator('#plan').boundingBox();
    await page.mouse.click(box.x + px, box.y + py);
  };
  try {
    let page;
    await t.test('an admin draws a zone on the plan and saves it', async () => {
      page = await open(`?token=${admin}`);
      await page.click('#zone-finish').catch(() => {}); // disabled: nothing happens
      await page.fill('#zone-name', 'Left column');
      await page.click('#zone-draw');
      for (const [x, y] of CORNERS) await clickWorld(page, x, y);
      assert.equal((await page.evaluate(() => window.uwbfuse.zones.draft)).length, 4, 'four corners clicked');
      await page.click('#zone-finish');
      assert.equal(await page.evaluate(() => window.uwbfuse.zones.unsaved), true);
      await page.click('#zones-save');
      await page.waitForFunction(() => /^Save zones: 1 zone stored/.test(document.querySelector('#zones-status').textContent));

      const stored = (await (await fetch(`${base}/api/v1/zones`)).json()).zones;
      assert.equal(stored.length, 1);
      assert.equal(stored[0].id, 'left-column');
      assert.equal(stored[0].name, 'Left column');
      stored[0].polygon.forEach(([x, y], i) => {
        assert.ok(Math.hypot(x - CORNERS[i][0], y - CORNERS[i][1]) < 0.01, `corner ${i} stored at (${x}, ${y}), clicked at ${CORNERS[i]} (within 1 cm)`);
      });
      const row = await page.$$eval('#zones-table tbody tr', (rows) => rows.map((r) => [...r.cells].map((c) => c.textContent)));
      assert.equal(row.length, 1);
      assert.equal(row[0][0], 'Left column');
      assert.equal(row[0][1], 'left-column');
      assert.match(row[0][2], /^0\.18 m²$/, 'area 0.3 m x 0.6 m');

      // The outline is drawn in the zone's colour: a pixel near the middle of its left edge.
      const [ex, ey] = await page.evaluate(() => window.uwbfuse.worldToPlanPx(0.15, 0.75));
      const near = await page.evaluate(([x, y]) => {
        const cv = document.querySelector('#plan');
        const k = cv.width / cv.getBoundingClientRect().width;
        const d = cv.getContext('2d').getImageData(Math.round(x * k) - 3, Math.round(y * k) - 3, 7, 7).data;
        const px = [];
        for (let i = 0; i < d.length; i += 4) px.push([d[i], d[i + 1], d[i + 2]]);
        return px;
      }, [ex, ey]);
      const dist = (p) => Math.hypot(p[0] - ZONE_RGB[0], p[1] - ZONE_RGB[1], p[2] - ZONE_RGB[2]);
      const best = Math.min(...near.map(dist));
      assert.ok(best < 40, `a pixel of the left edge has the zone colour (nearest ${best.toFixed(0)} away in RGB)`);
    });

    await t.test('the tag walks through: enter and exit from the stream, occupants from GET for a new page', async () => {
      await page.waitForFunction(() => {
        const z = window.uwbfuse.zones.zones[0];
        return z && z.occupants.includes('T0');
      }, null, { timeout: 60000 });
      assert.equal(await page.textContent('#zones-table tbody tr td.occupants'), 'T0');
      const entered = await page.evaluate(() => window.uwbfuse.zones.lastEvent);
      assert.equal(entered.enter, true);
      assert.equal(entered.zone, 'left-column');
      // The tag list names the zone T0 is in (it refreshes while on screen, as a user sees it).
      const zoneCell = '#tag-list tr[data-tag="T0"] td[data-field="zone"]';
      await page.locator('#lists-title').scrollIntoViewIfNeeded();
      await page.waitForFunction((sel) => document.querySelector(sel)?.textContent === 'Left column', zoneCell);

      // A page opened now knows T0 is inside before any event reaches it.
      const late = await open();
      await late.waitForFunction(() => window.uwbfuse.zones.zones.length === 1);
      const lateState = await late.evaluate(() => window.uwbfuse.zones);
      // Asked after the page's own GET: no exit stored yet means T0 was inside when the page asked.
      const stored = (await (await fetch(`${base}/api/v1/zone-events?zone=left-column`)).json()).events;
      if (lateState.events === 0 && !stored.some((e) => e.event === 'exit'))
        assert.deepEqual(lateState.zones[0].occupants, ['T0'], 'GET /api/v1/zones gave the occupant');
      else t.diagnostic('the tag left before the second page loaded; its initial state is not checked');
      await late.context().close();

      await page.waitForFunction(() => window.uwbfuse.zones.zones[0].occupants.length === 0, null, { timeout: 60000 });
      assert.equal(await page.textContent('#zones-table tbody tr td.occupants'), '–');
      const left = await page.evaluate(() => window.uwbfuse.zones.lastEvent);
      assert.equal(left.enter, false);
      await page.waitForFunction((sel) => document.querySelector(sel)?.textContent === '\u2013', zoneCell);

      // The stream carries an event as it is decided; the store commits it with the writer's next
      // batch, so under load the exit may be stored a little after the page has seen it.
      let events = [];
      for (const deadline = Date.now() + 10000; Date.now() < deadline;) {
        ({ events } = await (await fetch(`${base}/api/v1/zone-events?zone=left-column`)).json());
        if (events.length >= 2) break;
        await new Promise((r) => setTimeout(r, 100));
      }
      assert.deepEqual(events.map((e) => [e.tag, e.event]), [['T0', 'enter'], ['T0', 'exit']], 'one enter and one exit stored');
      assert.equal(events[0].ts, entered.ts, 'the enter the page saw is the stored one');
      assert.equal(events[1].ts, left.ts, 'the exit the page saw is the stored one');
      // Against the stored fused fixes: each event was decided by a fix of its own t and ts, and
      // every trusted fix of the dwell (1 s) before it was already on the new side.
      const fused = await allFixesOverRest(`${base}/`, { tag: 'T0', source: 'fused' });
      const inZone = (f) => f.x >= 0.15 && f.x <= 0.45 && f.y >= 0.45 && f.y <= 1.05;
      for (const [ev, inside] of [[events[0], true], [events[1], false]]) {
        assert.ok(fused.some((f) => f.t === ev.t && f.ts === ev.ts), `the ${ev.event} has a deciding fix (t ${ev.t} s)`);
        const dwell = fused.filter((f) => f.quality === 'ok' && f.t >= ev.t - 1.0 - 1e-9 && f.t <= ev.t + 1e-9);
        assert.ok(dwell.length >= 9, `about 10 fixes at 10 Hz in the dwell before the ${ev.event} (${dwell.length})`);
        assert.ok(dwell.every((f) => inZone(f) === inside), `every fix of the dwell before the ${ev.event} is ${inside ? 'inside' : 'outside'}`);
      }

      // The events as CSV from the panel: named by zone and time, holding the stored events.
      await page.selectOption('#zone-events-zone', 'left-column');
      const before = Date.now();
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#zone-events-csv')]);
      const file = path.join(tmp, 'zone-events.csv');
      await download.saveAs(file);
      const name = download.suggestedFilename();
      const m = /^uwbfuse-zone-events-left-column-to-(\d{8}T\d{4})(Z|[+-]\d{4})\.csv$/.exec(name);
      assert.ok(m, `named by zone and time: ${name}`);
      const minute = (ms) => { const d = new Date(ms); const p = (n) => String(n).padStart(2, '0');
        return `${d.getFullYear()}${p(d.getMonth() + 1)}${p(d.getDate())}T${p(d.getHours())}${p(d.getMinutes())}`; };
      assert.ok([minute(before), minute(Date.now())].includes(m[1]), `the time is now, local (${m[1]})`);
      const lines = fs.readFileSync(file, 'utf8').split('\r\n').filter(Boolean);
      assert.equal(lines[0], 'id,run,tag,zone,event,t,ts');
      assert.deepEqual(lines.slice(1).map((l) => l.split(',')).map(([id, , tag, zone, event, t, ts]) => [Number(id), tag, zone, event, Number(t), Number(ts)]),
        events.map((e) => [e.id, e.tag, e.zone, e.event, e.t, e.ts]), 'the stored events, oldest first');
      assert.match(await page.textContent('#zones-status'), /^Download zone events: saved uwbfuse-zone-events-left-column-to-/);
    });

    await t.test('Delete and Save remove the zone', async () => {
      await page.click('#zones-table button:has-text("Delete")');
      await page.click('#zones-save');
      await page.waitForFunction(() => /^Save zones: 0 zones stored/.test(document.querySelector('#zones-status').textContent));
      assert.deepEqual((await (await fetch(`${base}/api/v1/zones`)).json()).zones, []);
      assert.equal(await page.$$eval('#zones-table tbody tr', (r) => r.length), 0);
    });
    await t.test('without a token, Save is refused and says what to do', async () => {
      const page = await open();
      await page.fill('#zone-name', 'Nowhere');
      await page.click('#zone-draw');
      for (const [x, y] of CORNERS) await clickWorld(page, x, y);
      await page.click('#zone-finish');
      await page.click('#zones-save');
      await page.waitForFunction(() => /^Save zones refused/.test(document.querySelector('#zones-status').textContent));
      assert.match(await page.textContent('#zones-status'), /\(HTTP 401\).*enter an admin token/);
      assert.deepEqual((await (await fetch(`${base}/api/v1/zones`)).json()).zones, [], 'nothing stored (the zone above was deleted)');
      await page.context().close();
    });

    assert.deepEqual(pageErrors, [], 'no page errors');
  } finally {
    await browser.close();
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
