// Browser test of the plan's incremental trails (web/js/trail_layer.js) in Debian's Chromium: a
// known trail fed fix by fix, drawn after every fix as the live plan does, must give the same
// pixels as the trail drawn at once from the final state, fade towards its tail, and show nothing
// older than the trail window. The modules are served by the benchmark's feed server (no feed).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { chromium } from 'playwright-core';
import { startFeed } from './feed_server.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

test('incremental trails match a full redraw, fade with age and end at the window', { timeout: 60000 }, async () => {
  const feed = await startFeed({ tags: 0 });
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS });
  try {
    const page = await (await browser.newContext({ viewport: { width: 800, height: 600 }, deviceScaleFactor: 1 })).newPage();
    await page.goto(`http://127.0.0.1:${feed.port}/`, { waitUntil: 'load' });
    const r = await page.evaluate(async () => {
      const { FixState, parseFix } = await import('/js/fix_state.js');
      const { TrailLayer, SLICES, sliceAlpha } = await import('/js/trail_layer.js');
      const { makeTransform } = await import('/js/plan_geometry.js');
      const W = 400, H = 400;
      const canvas = () => { const c = document.createElement('canvas'); c.width = W; c.height = H; return c; };
      const staticCanvas = canvas();
      const sg = staticCanvas.getContext('2d');
      sg.fillStyle = '#ffffff';
      sg.fillRect(0, 0, W, H);
      const rect = { x: 0, y: 0, w: W, h: H };
      const tf = makeTransform({ minX: 0, maxX: 1, minY: 0, maxY: 1 }, rect);
      const colors = { uwb: '#d55e00', fused: '#0072b2' };
      const geo = { tf, dpr: 1, rect, colors, layers: { uwb: true, fused: true }, staticCanvas };
      // One tag moving along x at 0.09 m/s for 9.6 s, 10 fixes a second per source (window 5 s): the
      // last 0.6 s are in the current slice, drawn straight into the composite frame by frame.
      const st = new FixState();
      st.newConnection();
      const inc = new TrailLayer();
      const at = (t) => 0.05 + 0.09 * t;
      const a = canvas(), b = canvas();
      const END = 9.6;
      let early = null;
      for (let i = 0; i <= END * 10; i++) {
        const t = i / 10;
        st.accept(parseFix({ tag: 'T0', source: 'fused', run: 1, t, x: at(t), y: 0.5 }));
        st.accept(parseFix({ tag: 'T0', source: 'uwb', run: 1, t, x: at(t), y: 0.3 }));
        inc.sync(st, 'view', geo); // a frame after every fix pair, as the live plan draws
        inc.drawInto(a.getContext('2d'), geo);
        if (i === 5) { // half a second into the run: the first slice shows already
          const [u, v] = tf.toPx(at(0.2), 0.5);
          early = [...a.getContext('2d').getImageData(Math.round(u), Math.round(v), 1, 1).data.slice(0, 3)];
        }
      }
      const full = new TrailLayer();
      full.sync(st, 'view', geo);
      full.drawInto(b.getContext('2d'), geo);
      const da = a.getContext('2d').getImageData(0, 0, W, H).data, db = b.getContext('2d').getImageData(0, 0, W, H).data;
      let drawn = 0, differ = 0;
      for (let i = 0; i < da.length; i += 4) {
        const d = Math.max(Math.abs(da[i] - db[i]), Math.abs(da[i + 1] - db[i + 1]), Math.abs(da[i + 2] - db[i + 2]));
        if (db[i] < 250 || db[i + 1] < 250 || db[i + 2] < 250) drawn += 1;
        if (d > 24) differ += 1;
      }
      const px = (x, y) => { const [u, v] = tf.toPx(x, y); const k = 4 * (Math.round(v) * W + Math.round(u)); return [da[k], da[k + 1], da[k + 2]]; };
      const sliceS = st.trailWindowS / SLICES;
      const keptFrom = (Math.floor(END / sliceS) - (SLICES - 1)) * sliceS; // run clock of the oldest slice kept
      return {
        rebuildsInc: inc.rebuilds, rebuildsFull: full.rebuilds, drawn, differ, keptFrom, window: st.trailWindowS, end: END,
        head: px(at(END - 0.05), 0.5), middle: px(at(keptFrom + 1.5), 0.5), tail: px(at(keptFrom + 0.3), 0.5),
        expired: px(at(keptFrom - 0.3), 0.5), long: px(at(2), 0.5), dot: px(at(END - 0.1), 0.3),
        headAlpha: sliceAlpha(0), colours: colors, early,
      };
    });
    assert.equal(r.rebuildsInc, 1, 'fed fix by fix, the trail was drawn incrementally (one first build only)');
    assert.equal(r.rebuildsFull, 1);
    assert.ok(r.early[2] < 250 && r.early[0] < r.early[2], `the trail shows from the run's first second: ${r.early}`);
    assert.ok(r.drawn > 500, `the trail covers pixels (${r.drawn})`);
    assert.ok(r.differ <= r.drawn * 0.02, `incremental and full drawing agree: ${r.differ} of ${r.drawn} drawn pixels differ`);
    // The head: the fused colour #0072b2 blended over white at the newest slice's opacity.
    const expect = [0x00, 0x72, 0xb2].map((c) => 255 + r.headAlpha * (c - 255));
    r.head.forEach((v, i) => assert.ok(Math.abs(v - expect[i]) <= 20, `head pixel ${r.head} vs ${expect.map(Math.round)}`));
    const darkness = (p) => 3 * 255 - p[0] - p[1] - p[2];
    assert.ok(darkness(r.head) > darkness(r.middle) && darkness(r.middle) > darkness(r.tail) && darkness(r.tail) > 0,
      `the trail fades towards its tail: ${r.head} > ${r.middle} > ${r.tail}`);
    assert.ok(r.end - r.keptFrom <= r.window + 1e-9, `what is kept spans at most the window (${r.end - r.keptFrom} s)`);
    assert.deepEqual(r.expired, [255, 255, 255], 'a point older than the kept slices is gone');
    assert.deepEqual(r.long, [255, 255, 255], 'a point from 7 s before is gone (window 5 s)');
    assert.ok(r.dot[0] > r.dot[1] && r.dot[1] > r.dot[2] && r.dot[2] < 200, `a recent UWB dot in the UWB colour: ${r.dot}`);
  } finally {
    await browser.close().catch(() => {});
    await feed.close();
  }
});
