// Browser test of the fix quality on the live dashboard (Debian's Chromium): the benchmark's feed
// server streams three tags over a real WebSocket in the server's JSON, T0 with quality ok, T1
// degraded, T2 reinit (the real engine makes those only when its filter struggles or restarts,
// which a test cannot call up on demand; the server's side of the field is tested in
// tests/server/fix_quality_test.cpp). The plan must draw each with its own look (the marker keys
// of the last frame, and the pixels: a solid disc, a pale hatched one, a hollow one), the legend
// must explain both, the last-fix table and the hover readout must say the quality.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { chromium } from 'playwright-core';
import { startFeed } from './feed_server.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

const QUALITY = ['ok', 'degraded', 'reinit']; // of tags T0, T1, T2
// Far enough apart (0.45 m, about 180 px here) that no marker or label overlaps another, and
// clear of the reference points, their path and the axes, so the pixels at a marker are its own.
const CENTRES = [[0.15, 0.15], [0.6, 0.15], [1.05, 0.15]];

test('degraded and reinit fixes have their own markers, legend entries and table text', { timeout: 60000 }, async () => {
  const feed = await startFeed({ tags: 3, hz: 10, quality: (k) => QUALITY[k], centre: (k) => CENTRES[k] });
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS });
  try {
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1, colorScheme: 'light' })).newPage();
    page.setDefaultTimeout(15000);
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`http://127.0.0.1:${feed.port}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse.connection === 'live' && window.uwbfuse.fixesReceived > 30);
    assert.equal(await page.evaluate(() => window.uwbfuse.rejected), 0, 'every fix with a quality is accepted');

    // The marker looks of the last frame: one per tag and source, the tag's quality.
    await page.waitForFunction(() => window.uwbfuse.planMarkers.length === 6);
    const looks = Object.fromEntries((await page.evaluate(() => window.uwbfuse.planMarkers)).map((m) => [`${m.tag}/${m.source}`, m.look]));
    for (const [k, q] of QUALITY.entries()) {
      assert.equal(looks[`T${k}/fused`], q, `T${k} fused`);
      assert.equal(looks[`T${k}/uwb`], q, `T${k} uwb`);
    }

    // The pixels: only the fused discs on the plan (no trails, ellipses or diamonds over them).
    for (const layer of ['trails', 'ellipse', 'uwb']) await page.uncheck(`input[data-layer="${layer}"]`);
    await page.waitForFunction(() => window.uwbfuse.planMarkers.every((m) => m.source === 'fused'));
    const px = await page.evaluate(() => {
      // One synchronous read: the canvas holds exactly the frame planMarkers describes.
      const ctx = document.getElementById('plan').getContext('2d');
      const rgb = (x, y) => [...ctx.getImageData(Math.round(x), Math.round(y), 1, 1).data.slice(0, 3)];
      const out = {};
      for (const m of window.uwbfuse.planMarkers) {
        const centre = [];
        for (let dy = -2; dy <= 2; dy++) for (let dx = -2; dx <= 2; dx++) centre.push(rgb(m.x + dx, m.y + dy));
        const mean = [0, 1, 2].map((c) => centre.reduce((a, p) => a + p[c], 0) / centre.length);
        // Along the horizontal radius, 5..9 px out: where an outline or ring is.
        const ring = [5, 6, 7, 8, 9].flatMap((d) => [rgb(m.x + d, m.y), rgb(m.x - d, m.y)]);
        out[m.tag] = { mean, ring };
      }
      const bg = getComputedStyle(document.documentElement).getPropertyValue('--plan-bg').trim();
      const fused = getComputedStyle(document.documentElement).getPropertyValue('--c-fused').trim();
      return { out, bg, fused };
    });
    const hex = (h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
    const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    const bg = hex(px.bg), fused = hex(px.fused);
    const { T0, T1, T2 } = px.out;
    assert.ok(dist(T0.mean, fused) < 30, `ok: a solid disc in the fused colour (${T0.mean} vs ${fused})`);
    assert.ok(dist(T1.mean, fused) > 60 && dist(T1.mean, bg) > 60, `degraded: pale and hatched, neither solid nor empty (${T1.mean})`);
    assert.ok(dist(T2.mean, bg) < 40, `reinit: hollow, the background shows at its centre (${T2.mean} vs ${bg})`);
    assert.ok(T2.ring.some((p) => dist(p, fused) < 80), 'reinit: its ring is drawn in the fused colour');

    // The legend explains both looks.
    const legend = await page.textContent('.legend');
    assert.match(legend, /Degraded fix/);
    assert.match(legend, /Filter restarted/);

    // The last-fix table says the quality, and marks the row with it (refreshed once a second).
    for (const [k, q] of QUALITY.entries()) {
      for (const source of ['uwb', 'fused']) {
        const row = `#fix-table tr[data-tag="T${k}"][data-source="${source}"]`;
        await page.waitForFunction(([sel, want]) => document.querySelector(`${sel} td[data-field="quality"]`)?.textContent === want, [row, q]);
        assert.equal(await page.getAttribute(row, 'data-quality'), q);
      }
    }
    const weight = (k) => page.$eval(`#fix-table tr[data-tag="T${k}"][data-source="fused"] td[data-field="quality"]`, (td) => getComputedStyle(td).fontWeight);
    assert.equal(await weight(0), '400', 'ok is plain');
    assert.equal(await weight(1), '600', 'degraded stands out');
    assert.equal(await weight(2), '600', 'reinit stands out');
    assert.equal(await page.textContent('#fix-table thead th:nth-child(3)'), 'Quality');

    // Hovering the reinit marker: the readout names the quality.
    const t2 = (await page.evaluate(() => window.uwbfuse.planMarkers)).find((m) => m.tag === 'T2');
    const box = await page.locator('#plan').boundingBox();
    await page.mouse.move(box.x + t2.x, box.y + t2.y);
    await page.waitForSelector('#plan-hover:not([hidden])');
    assert.equal(await page.getAttribute('#plan-hover', 'data-tag'), 'T2');
    assert.match(await page.textContent('#plan-hover'), /quality reinit/);
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
    await feed.close();
  }
});
