// Browser test of the floor plan and the height views (docs/dashboard.md, "Floor plan", "Height"),
// in Debian's Chromium:
// - against the real `uwbfuse serve` (simulator, SQLite in a temporary folder): a PNG made here,
//   red on its left half and blue on its right, uploaded through the Administration panel with an
//   admin token and placed through its fields, is drawn on the plan where its placement says,
//   under the anchors; the two-point calibration (two clicks on the image, a distance in m, where
//   point 1 lies, the direction 1 -> 2) computes the scale, rotation and origin, which Save
//   stores (GET /api/v1/floorplan/placement); a paper site, flat, shows no side view;
// - against the feed server (the real engine will not put tags at chosen heights): three tags at
//   0.3, 1.5 and 2.4 m with qualities ok, degraded and reinit: the side view appears, places each
//   at its height with a ±1 sigma bar, in the marker look of its quality (the plan's), and the
//   last-fix table and the hover readout give z ± sigma in m.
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
import { makePng } from './png_image.mjs';

const W = 200, H = 100; // image pixels; red for u < 100, blue from there
const RED = [255, 0, 0], BLUE = [0, 0, 255];
const PLACED = { origin: { x: 0, y: 1.2 }, metres_per_pixel: 0.006, rotation_deg: 0 }; // covers x 0..1.2, y 0.6..1.2 m

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');
const launch = () => chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });

// Distance (m) from p to the segment a-b.
function segmentDistance(p, a, b) {
  const dx = b.x - a.x, dy = b.y - a.y;
  const t = Math.max(0, Math.min(1, ((p.x - a.x) * dx + (p.y - a.y) * dy) / (dx * dx + dy * dy || 1)));
  return Math.hypot(p.x - a.x - t * dx, p.y - a.y - t * dy);
}

test('floor plan: uploaded through the page, drawn under the plan, calibrated by two points', { timeout: 120000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-floorplan-'));
  const db = path.join(tmp, 'f.db');
  const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { encoding: 'utf8' }).trim().split('\n').pop().trim();
  const server = await startServer({ bin, db, speed: 5 });
  const base = `http://127.0.0.1:${server.port}`;
  const browser = await launch();
  const errors = [];
  try {
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 1000 }, deviceScaleFactor: 1, colorScheme: 'light' })).newPage();
    page.setDefaultTimeout(20000);
    page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
    page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
    await page.goto(`${base}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse.connection === 'live' && window.uwbfuse.floorplan.loads > 0);
    assert.equal((await page.evaluate(() => window.uwbfuse.floorplan)).loaded, false, 'no floor plan stored yet');
    // Only the background: no markers, trails or ellipses over the pixels read below.
    for (const layer of ['uwb', 'fused', 'trails', 'ellipse']) await page.uncheck(`input[data-layer="${layer}"]`);

    // Where to read the image's two halves: inside each, clear of the reference points, their
    // path and the grid lines (every 0.2 m at this size).
    const points = (await (await fetch(`${base}/api/v1/reference-points`)).json()).reference_points;
    const clear = (p) => points.every((q, i) => Math.hypot(p.x - q.x, p.y - q.y) > 0.1 &&
      (i === 0 || segmentDistance(p, points[i - 1], q) > 0.05));
    const candidates = (x0) => [1.1, 1.05, 0.95, 0.9, 0.75, 0.7, 0.65].flatMap((y) => [0.1, 0.3, 0.5].map((dx) => ({ x: x0 + dx, y })));
    const redAt = candidates(0).find(clear), blueAt = candidates(0.6).find(clear);
    assert.ok(redAt && blueAt, 'sample points clear of the reference points');
    const sample = (spots) => page.evaluate((spots) => {
      const ctx = document.getElementById('plan').getContext('2d');
      return spots.map(({ x, y }) => {
        const [px, py] = window.uwbfuse.worldToPlanPx(x, y);
        const d = ctx.getImageData(Math.round(px) - 2, Math.round(py) - 2, 5, 5).data;
        const mean = [0, 1, 2].map((c) => { let s = 0; for (let i = c; i < d.length; i += 4) s += d[i]; return s / 25; });
        return mean;
      });
    }, spots);
    const [redBefore, blueBefore] = await sample([redAt, blueAt]);
    for (const c of [redBefore, blueBefore]) assert.ok(Math.abs(c[0] - c[2]) < 30, `plain background before the upload: ${c}`);

    await t.test('upload and place through the Administration panel', async () => {
      await page.fill('#admin-token', admin);
      await page.click('#token-form button[type=submit]');
      // Refused in the page before any request: nothing chosen.
      await page.click('#floorplan-upload');
      assert.match(await page.textContent('#floorplan-status'), /^Upload floor plan refused: choose a PNG, JPEG or SVG file first\.$/);
      const png = makePng(W, H, (u) => (u < W / 2 ? RED : BLUE));
      await page.setInputFiles('#floorplan-file', { name: 'hall.png', mimeType: 'image/png', buffer: png });
      await page.click('#floorplan-upload');
      await page.waitForFunction(() => document.querySelector('#floorplan-status').dataset.ok === 'true');
      assert.match(await page.textContent('#floorplan-status'), /^Upload floor plan: hall\.png stored \(image\/png, \d+\.\d KiB\)$/);
      await page.waitForFunction(() => window.uwbfuse.floorplan.loaded);
      const fp = await page.evaluate(() => window.uwbfuse.floorplan);
      assert.equal(fp.width, W);
      assert.equal(fp.height, H);
      assert.equal(fp.mediaType, 'image/png');
      assert.equal(fp.bytes, png.length);
      // The server holds the very bytes.
      const stored = Buffer.from(await (await fetch(`${base}/api/v1/floorplan`)).arrayBuffer());
      assert.ok(stored.equals(png), 'GET /api/v1/floorplan returns the uploaded bytes');

      await page.fill('#floorplan-origin-x', String(PLACED.origin.x));
      await page.fill('#floorplan-origin-y', String(PLACED.origin.y));
      await page.fill('#floorplan-mpp', String(PLACED.metres_per_pixel));
      await page.fill('#floorplan-rotation', String(PLACED.rotation_deg));
      await page.click('#floorplan-place-save');
      await page.waitForFunction(() => /^Save placement: origin \(0\.000, 1\.200\) m, 0\.006000 m\/px, 0\.0°$/.test(document.querySelector('#floorplan-status').textContent));
      const placement = await (await fetch(`${base}/api/v1/floorplan/placement`)).json();
      assert.deepEqual({ origin: placement.origin, metres_per_pixel: placement.metres_per_pixel, rotation_deg: placement.rotation_deg }, PLACED);
    });

    await t.test('drawn where the placement says, under the anchors', async () => {
      await page.waitForFunction(() => window.uwbfuse.floorplan.placement.metres_per_pixel === 0.006);
      let red, blue;
      for (let i = 0; i < 50; i++) {
        [red, blue] = await sample([redAt, blueAt]);
        if (red[0] - red[2] > 100 && blue[2] - blue[0] > 100) break;
        await sleep(100);
      }
      assert.ok(red[0] - red[2] > 100 && red[0] - red[1] > 100, `the left half is red at (${redAt.x}, ${redAt.y}) m: ${red}`);
      assert.ok(blue[2] - blue[0] > 100 && blue[2] - blue[1] > 100, `the right half is blue at (${blueAt.x}, ${blueAt.y}) m: ${blue}`);
      // Outside the image (below y = 0.6 m, left of x = 0) the background is untouched.
      const [outside] = await sample([{ x: -0.08, y: 0.3 }]);
      assert.ok(Math.abs(outside[0] - outside[2]) < 30, `no image outside its placement: ${outside}`);
      // The anchor at the image's top-left corner, (0, 1.2) m, is drawn over it.
      const anchors = (await (await fetch(`${base}/api/v1/anchors`)).json()).anchors;
      const corner = anchors.find((a) => Math.abs(a.x) < 1e-9 && Math.abs(a.y - 1.2) < 1e-9);
      assert.ok(corner, 'an anchor at (0, 1.2) m');
      const atAnchor = await page.evaluate(({ x, y }) => {
        const [px, py] = window.uwbfuse.worldToPlanPx(x, y);
        return [...document.getElementById('plan').getContext('2d').getImageData(Math.round(px), Math.round(py) + 2, 1, 1).data.slice(0, 3)];
      }, corner);
      assert.ok(Math.max(...atAnchor) < 100, `the anchor's dark triangle over the image: ${atAnchor}`);
      fs.mkdirSync(ARTIFACTS, { recursive: true });
      await page.locator('.plan-panel').screenshot({ path: path.join(ARTIFACTS, 'floorplan.png') });
    });

    await t.test('two-point calibration: scale, rotation and origin from two clicks', async () => {
      await page.locator('#floorplan-calib').scrollIntoViewIfNeeded();
      await page.waitForFunction(() => window.uwbfuse.floorplanAdmin.fit !== null);
      const clickImage = async (u, v) => {
        const { fit } = await page.evaluate(() => window.uwbfuse.floorplanAdmin);
        const box = await page.locator('#floorplan-calib').boundingBox();
        await page.mouse.click(box.x + fit.ox + u * fit.k, box.y + fit.oy + v * fit.k);
      };
      await page.click('#floorplan-calib-compute');
      assert.match(await page.textContent('#floorplan-status'), /^Calibrate refused: click two points of the image first\.$/);
      await clickImage(20, 50);
      await clickImage(180, 50);
      const picked = (await page.evaluate(() => window.uwbfuse.floorplanAdmin)).points;
      assert.equal(picked.length, 2);
      assert.ok(Math.abs(picked[0].u - 20) < 1 && Math.abs(picked[0].v - 50) < 1 && Math.abs(picked[1].u - 180) < 1, JSON.stringify(picked));
      assert.match(await page.textContent('#floorplan-calib-points'), /^1: \(\d+\.\d, \d+\.\d\) px, 2: \(\d+\.\d, \d+\.\d\) px$/);
      // 160 px are 4 m; point 1 stands at (1, 2) m and 1 -> 2 runs along +y (90°).
      await page.fill('#floorplan-calib-distance', '4');
      await page.fill('#floorplan-calib-x', '1');
      await page.fill('#floorplan-calib-y', '2');
      await page.fill('#floorplan-calib-direction', '90');
      await page.click('#floorplan-calib-compute');
      assert.match(await page.textContent('#floorplan-status'), /^Calibrate: \d+\.\d px = 4 m: 0\.02\d+ m\/px; press Save placement to store it$/);
      const px = Math.hypot(picked[1].u - picked[0].u, picked[1].v - picked[0].v);
      const mpp = Number(await page.inputValue('#floorplan-mpp'));
      assert.ok(Math.abs(mpp - 4 / px) < 1e-5, `scale ${mpp} m/px, want ${4 / px}`);
      assert.ok(Math.abs(mpp - 0.025) < 0.025 * 0.01, `within 1 % of 4 m / 160 px: ${mpp}`);
      const rot = Number(await page.inputValue('#floorplan-rotation'));
      assert.ok(Math.abs(rot - 90) < 0.5, `rotation ${rot}°`);
      // Point 1 at (1, 2) m: with the image turned 90°, pixel (20, 50) sits 50 px along x and 20 px along y of the origin.
      const ox = Number(await page.inputValue('#floorplan-origin-x')), oy = Number(await page.inputValue('#floorplan-origin-y'));
      assert.ok(Math.abs(ox - (1 - 50 * mpp)) < 0.02 && Math.abs(oy - (2 - 20 * mpp)) < 0.02, `origin (${ox}, ${oy}) m`);
      await page.click('#floorplan-place-save');
      await page.waitForFunction(() => /^Save placement: /.test(document.querySelector('#floorplan-status').textContent));
      const stored = await (await fetch(`${base}/api/v1/floorplan/placement`)).json();
      assert.ok(Math.abs(stored.metres_per_pixel - mpp) < 1e-9);
      assert.ok(Math.abs(stored.rotation_deg - rot) < 1e-9);
      assert.equal(stored.image.media_type, 'image/png');
      await page.waitForFunction((m) => window.uwbfuse.floorplan.placement.metres_per_pixel === m, stored.metres_per_pixel);
    });

    await t.test('a flat site has no side view; the table gives z ± sigma in m', async () => {
      const side = await page.evaluate(() => window.uwbfuse.sideView);
      assert.equal(side.shown, false, side.why);
      assert.equal(await page.isHidden('#side-box'), true);
      assert.equal(await page.textContent('#fix-table thead th:nth-child(6)'), 'z ± σ');
      await page.waitForSelector('#fix-table td[data-field="z"]');
      await page.waitForFunction(() => /\S/.test(document.querySelector('#fix-table td[data-field="z"]').textContent));
      assert.match(await page.textContent('#fix-table td[data-field="z"]'), /^-?\d+\.\d{3}( ± \d+\.\d{3})? m$/);
    });
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});

const HEIGHTS = [0.3, 1.5, 2.4], QUALITY = ['ok', 'degraded', 'reinit'], SIGMA_Z = 0.02; // m
const CENTRES = [[0.15, 0.15], [0.6, 0.15], [1.05, 0.15]];

test('height: side view for tags at height, with ±1 sigma and quality; z ± sigma in the table and hover', { timeout: 60000 }, async () => {
  const feed = await startFeed({ tags: 3, hz: 10, quality: (k) => QUALITY[k], centre: (k) => CENTRES[k],
    height: (k) => HEIGHTS[k], szz: () => SIGMA_Z ** 2 });
  const browser = await launch();
  try {
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 1000 }, deviceScaleFactor: 1, colorScheme: 'light' })).newPage();
    page.setDefaultTimeout(15000);
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`http://127.0.0.1:${feed.port}/`, { waitUntil: 'load' });
    // Once the anchors are in (the verdict is taken again when they arrive).
    await page.waitForFunction(() => window.uwbfuse.connection === 'live' && window.uwbfuse.sideView.markers.length === 6 &&
      /the anchors$/.test(window.uwbfuse.sideView.why));
    const side = await page.evaluate(() => window.uwbfuse.sideView);
    assert.equal(side.shown, true);
    assert.equal(await page.isVisible('#side-box'), true);
    // The anchors are flat (0.3 m): T1 at 1.5 m or T2 at 2.4 m, with sigma 2 cm, makes the site
    // 3D (whichever the page heard of first).
    assert.match(side.why, /^(T1 at 1\.50 m, 1\.20 m|T2 at 2\.40 m, 2\.10 m) above the anchors$/);
    assert.match(await page.textContent('#side-box figcaption'), /x–z, m.*±1 σ of z/);
    const plan = Object.fromEntries((await page.evaluate(() => window.uwbfuse.planMarkers)).map((m) => [`${m.tag}/${m.source}`, m.look]));
    for (const m of side.markers) {
      const k = Number(m.tag.slice(1));
      assert.equal(m.z, HEIGHTS[k], `${m.tag} at its height`);
      assert.ok(Math.abs(m.sigmaZ - SIGMA_Z) < 1e-12, `${m.tag}'s sigma of z`);
      assert.equal(m.look, QUALITY[k], `${m.tag} ${m.source}: its quality's look`);
      assert.equal(m.look, plan[`${m.tag}/${m.source}`], 'the same look as on the plan');
    }
    // Higher tags are higher on the canvas, and the range holds the top bar.
    const fused = side.markers.filter((m) => m.source === 'fused').sort((a, b) => a.z - b.z);
    assert.ok(fused[0].py > fused[1].py && fused[1].py > fused[2].py, 'z up');
    assert.ok(side.range.maxZ >= 2.4 + SIGMA_Z && side.range.minZ <= 0);
    // Pixels: the ok fused disc is filled with the fused colour; beside the degraded one its bar.
    const px = await page.evaluate(() => {
      const cv = document.getElementById('side-view');
      const ctx = cv.getContext('2d');
      const m = window.uwbfuse.sideView.markers.find((q) => q.tag === 'T0' && q.source === 'fused');
      const rgb = (x, y) => [...ctx.getImageData(Math.round(x), Math.round(y), 1, 1).data.slice(0, 3)];
      return { centre: rgb(m.px, m.py), fused: getComputedStyle(document.documentElement).getPropertyValue('--c-fused').trim() };
    });
    const hex = (h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
    const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    assert.ok(dist(px.centre, hex(px.fused)) < 60, `T0's ok disc in the fused colour: ${px.centre} vs ${px.fused}`);

    // The last-fix table and the hover: z ± sigma with its unit.
    await page.waitForFunction(() => document.querySelector('#fix-table tr[data-tag="T1"][data-source="fused"] td[data-field="z"]')?.textContent !== '');
    assert.equal(await page.textContent('#fix-table tr[data-tag="T1"][data-source="fused"] td[data-field="z"]'), '1.500 ± 0.020 m');
    assert.equal(await page.textContent('#fix-table tr[data-tag="T2"][data-source="uwb"] td[data-field="z"]'), '2.400 ± 0.020 m');
    for (const layer of ['trails', 'ellipse', 'uwb']) await page.uncheck(`input[data-layer="${layer}"]`);
    await page.waitForFunction(() => window.uwbfuse.planMarkers.every((m) => m.source === 'fused'));
    const box = await page.locator('#plan').boundingBox();
    let text = '';
    for (let i = 0; i < 20 && !/T1/.test(text); i++) {
      // The tag circles (5 cm): follow it.
      const m = (await page.evaluate(() => window.uwbfuse.planMarkers)).find((q) => q.tag === 'T1');
      await page.mouse.move(box.x + m.x, box.y + m.y);
      text = (await page.textContent('#plan-hover')) || '';
    }
    assert.match(text, /T1 EKF fused/);
    assert.match(text, /z 1\.500 ± 0\.020 m/);
    assert.match(text, /quality degraded/);
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
    await feed.close();
  }
});
