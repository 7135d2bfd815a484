// Browser test of editing a saved zone on the live plan (docs/dashboard.md, "Zones") against a real
// `serve --sim paper`: a zone stored over REST is selected with Edit, one corner dragged on the
// plan (the press moves the corner, not the plan), and Cancel puts it back as it was with nothing
// stored; then the corner is dragged again and the zone renamed, refused input is marked beside
// its field (an empty name, z max below z min: nothing sent; a z min the server refuses: its
// message beside the field), and Save stores it: read back over REST, and again after a reload of
// the page, with the new corner and name under the same id.
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/zone_edit.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

const SQUARE = [[0.2, 0.2], [0.6, 0.2], [0.6, 0.6], [0.2, 0.6]];
const MOVED_TO = [0.8, 0.7]; // where the third corner is dragged (m)

test('zones: a saved zone edited on the plan, cancelled, then saved and read back', { timeout: 120000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-zone-edit-'));
  const db = path.join(tmp, 'u.db');
  const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { encoding: 'utf8' }).trim().split('\n').pop().trim();
  const server = await startServer({ bin, db, speed: 1 });
  const base = `http://127.0.0.1:${server.port}`;
  const zonesOverRest = async () => (await (await fetch(`${base}/api/v1/zones`)).json());
  const put = await fetch(`${base}/api/v1/zones`, {
    method: 'PUT', headers: { Authorization: `Bearer ${admin}`, 'Content-Type': 'application/json' },
    body: JSON.stringify({ dwell_s: 2, zones: [{ id: 'bay', name: 'Bay', polygon: SQUARE, z_min: null, z_max: null },
      { id: 'aisle', name: 'Aisle', polygon: [[0.9, 0.1], [1.1, 0.1], [1.1, 0.3]], z_min: null, z_max: 3 }] }),
  });
  assert.equal(put.status, 200, await put.text());
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const pageErrors = [];
  const page = await (await browser.newContext({ viewport: { width: 1366, height: 900 } })).newPage();
  page.setDefaultTimeout(20000);
  page.on('pageerror', (e) => pageErrors.push(e.message));
  const loaded = () => page.waitForFunction(() => window.uwbfuse.connection === 'live' && window.uwbfuse.worldToPlanPx(0, 0) !== null
    && window.uwbfuse.zones.zones.length === 2);
  // Presses at world (x0, y0), moves to (x1, y1) in steps, releases: a drag with the mouse.
  const drag = async ([x0, y0], [x1, y1]) => {
    await page.locator('#plan').scrollIntoViewIfNeeded();
    const box = await page.locator('#plan').boundingBox();
    const at = async (x, y) => { const [px, py] = await page.evaluate(([wx, wy]) => window.uwbfuse.worldToPlanPx(wx, wy), [x, y]); return [box.x + px, box.y + py]; };
    const [ax, ay] = await at(x0, y0);
    const [bx, by] = await at(x1, y1);
    await page.mouse.move(ax, ay);
    await page.mouse.down();
    await page.mouse.move(bx, by, { steps: 8 });
    await page.mouse.up();
  };
  const bay = async () => (await page.evaluate(() => window.uwbfuse.zones)).zones.find((z) => z.id === 'bay');
  const near = (p, q) => Math.hypot(p[0] - q[0], p[1] - q[1]) < 0.01;
  const errorBeside = (input) => page.$eval(input, (i) => (i.nextElementSibling && i.nextElementSibling.classList.contains('field-error')
    ? i.nextElementSibling.textContent : null));
  const statusAfter = async (action) => {
    await page.evaluate(() => { document.getElementById('zones-status').textContent = ''; });
    await action();
    await page.waitForFunction(() => document.getElementById('zones-status').textContent !== '');
    return page.textContent('#zones-status');
  };
  try {
    await page.goto(`${base}/?token=${admin}`, { waitUntil: 'load' });
    await loaded();

    await t.test('Edit selects the zone; a dragged corner moves, the plan does not; Cancel restores it', async () => {
      assert.equal(await page.isVisible('#zone-edit'), false, 'no edit form before Edit');
      await page.click('#zones-table tr[data-zone="bay"] button:has-text("Edit")');
      assert.equal(await page.isVisible('#zone-edit'), true);
      assert.equal(await page.inputValue('#zone-edit-name'), 'Bay');
      assert.equal(await page.inputValue('#zone-edit-zmin'), '');
      assert.equal(await page.textContent('#zone-edit-id'), 'bay');
      assert.equal((await page.evaluate(() => window.uwbfuse.zones)).editing, 'bay');
      assert.equal(await page.isDisabled('#zones-save'), true, 'one Save at a time');
      const originPx = await page.evaluate(() => window.uwbfuse.worldToPlanPx(0, 0));
      await drag(SQUARE[2], MOVED_TO);
      const moved = await bay();
      assert.ok(near(moved.polygon[2], MOVED_TO), `corner 2 followed the pointer: ${moved.polygon[2]}`);
      assert.deepEqual(moved.polygon.filter((_, i) => i !== 2), SQUARE.filter((_, i) => i !== 2), 'the other corners stay');
      assert.deepEqual(await page.evaluate(() => window.uwbfuse.worldToPlanPx(0, 0)), originPx, 'the drag did not pan the plan');
      assert.match(await statusAfter(() => page.click('#zone-edit-cancel')), /Edit zone bay: cancelled; the zone is as it was/);
      assert.deepEqual((await bay()).polygon, SQUARE, 'Cancel restored the outline');
      assert.equal(await page.isVisible('#zone-edit'), false);
      assert.deepEqual((await zonesOverRest()).zones.find((z) => z.id === 'bay').polygon, SQUARE, 'nothing stored');
      // A press away from the corners pans as before.
      await drag([0.4, 0.4], [0.5, 0.4]);
      assert.notDeepEqual(await page.evaluate(() => window.uwbfuse.worldToPlanPx(0, 0)), originPx, 'without an edit a drag pans');
      await page.click('#plan-reset');
    });

    await t.test('refused fields are marked beside them; a valid edit is saved', async () => {
      await page.click('#zones-table tr[data-zone="bay"] button:has-text("Edit")');
      await drag(SQUARE[2], MOVED_TO);
      await page.fill('#zone-edit-name', '');
      await page.fill('#zone-edit-zmin', '2');
      await page.fill('#zone-edit-zmax', '1');
      assert.match(await statusAfter(() => page.click('#zone-edit-save')), /Save zone bay refused: correct the field marked; nothing was saved/);
      assert.match(await errorBeside('#zone-edit-name'), /empty: enter the zone's name/);
      assert.match(await errorBeside('#zone-edit-zmax'), /below z min/);
      assert.equal(await errorBeside('#zone-edit-zmin'), null);
      assert.equal(await page.getAttribute('#zone-edit-zmax', 'aria-invalid'), 'true');
      // A bound the page takes but the server refuses: the server's words, beside the field.
      await page.fill('#zone-edit-name', 'Loading bay');
      await page.fill('#zone-edit-zmin', '20000');
      await page.fill('#zone-edit-zmax', '');
      assert.equal(await errorBeside('#zone-edit-name'), null, 'editing a field clears its message');
      assert.match(await statusAfter(() => page.click('#zone-edit-save')), /Save zone bay refused \(HTTP 400\): .*zones\[0\]\.z_min/);
      assert.match(await errorBeside('#zone-edit-zmin'), /finite number within \+\/-10000 m/);
      assert.deepEqual((await zonesOverRest()).zones.find((z) => z.id === 'bay').polygon, SQUARE, 'nothing stored');

      await page.fill('#zone-edit-zmin', '-0.5');
      assert.match(await statusAfter(() => page.click('#zone-edit-save')), /^Save zone bay: 2 zones stored \(dwell 2 s\)/);
      assert.equal(await page.isVisible('#zone-edit'), false, 'the form closes once stored');
      const stored = await zonesOverRest();
      assert.equal(stored.dwell_s, 2, 'the dwell time kept');
      const z = stored.zones.find((q) => q.id === 'bay');
      assert.equal(z.name, 'Loading bay');
      assert.equal(z.z_min, -0.5);
      assert.equal(z.z_max, null);
      assert.ok(near(z.polygon[2], MOVED_TO), `corner 2 stored where it was dropped: ${z.polygon[2]}`);
      assert.deepEqual(z.polygon.filter((_, i) => i !== 2), SQUARE.filter((_, i) => i !== 2));
      assert.deepEqual(stored.zones.find((q) => q.id === 'aisle').polygon, [[0.9, 0.1], [1.1, 0.1], [1.1, 0.3]], 'the other zone untouched');
      assert.equal(stored.zones.find((q) => q.id === 'aisle').z_max, 3);
    });

    await t.test('after a reload the page shows the edited zone, as REST has it', async () => {
      await page.reload({ waitUntil: 'load' });
      await loaded();
      const shown = await bay();
      const rest = (await zonesOverRest()).zones.find((q) => q.id === 'bay');
      assert.equal(shown.name, 'Loading bay');
      assert.deepEqual(shown.polygon, rest.polygon);
      assert.ok(near(rest.polygon[2], MOVED_TO));
      assert.equal(await page.textContent('#zones-table tr[data-zone="bay"] th'), 'Loading bay');
    });
    assert.deepEqual(pageErrors, [], 'no page errors');
  } finally {
    await browser.close();
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
