// Browser test of the dashboard's first paint against a real `uwbfuse serve --sim paper`: the plan
// is drawn with each tag's last fix (/api/v1/tags) before the stream has opened, with the fix's
// real age (an old one drawn stale, never as live), and not veiled as "not live" during the first
// connect. The stream is kept from opening by refusing its worker's script, so "before the stream
// opened" holds however slow the machine is.
//
// Run from the repo root: UWBFUSE_BIN=$PWD/build/server/cli/uwbfuse node --test tests/browser/first_paint.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';
import { waitForRunStopped } from './rest_reads.mjs';

// A page whose stream cannot start: its module worker's script is refused.
async function pageWithoutStream(browser, base) {
  const context = await browser.newContext({ viewport: { width: 1366, height: 900 } });
  const page = await context.newPage();
  page.setDefaultTimeout(30000);
  let refused = 0;
  await page.route('**/js/stream_worker.js', (route) => { refused += 1; return route.abort(); });
  await page.goto(base, { waitUntil: 'load' });
  return { page, refused: () => refused };
}

test('first paint: the last fixes are drawn before the stream opens, old ones stale', { timeout: 180000 }, async (t) => {
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-first-paint-test-'));
  let server = null, browser = null;
  try {
    // Speed 40: the paper's run ends within seconds, so the same server then has only old fixes.
    server = await startServer({ bin: serverBinary(), db: path.join(tmp, 'fp.db'), speed: 40 });
    const base = `http://127.0.0.1:${server.port}/`;
    const get = async (p) => (await fetch(`${base}api/v1/${p}`)).json();
    const runId = (await get('health')).run.id;
    for (let i = 0; !(await get('tags')).tags.some((tg) => tg.last && tg.last.fused); i++) {
      assert.ok(i < 600, 'the server stores a fused fix');
      await sleep(100);
    }
    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });

    await t.test('without a stream, the plan shows the last fixes, not veiled, the header connecting', async () => {
      const { page, refused } = await pageWithoutStream(browser, base);
      await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.planMarkers.some((m) => m.source === 'fused'));
      const s = await page.evaluate(() => ({ timing: window.uwbfuse.timing, connection: window.uwbfuse.connection,
        veiled: window.uwbfuse.planVeiled, state: document.getElementById('conn-state').dataset.state }));
      assert.ok(refused() >= 1, 'the worker script was asked for and refused');
      assert.equal(s.timing.streamOpenMs, null, 'the stream never opened');
      assert.equal(s.timing.firstFixOrigin, 'rest', 'the first fix drawn came from /api/v1/tags');
      assert.ok(s.timing.firstFixDrawnMs > 0);
      assert.equal(s.timing.firstStreamFixDrawnMs, null);
      assert.equal(s.connection, 'connecting');
      assert.equal(s.state, 'connecting', 'the header does not say live');
      assert.equal(s.veiled, false, 'the first connect does not veil the plan as "not live"');
      await page.context().close();
    });

    await waitForRunStopped(base, runId, 90000);
    await sleep(4000); // the last fix is now clearly older than the 3 s stale limit

    await t.test('a last fix older than the stale limit is drawn stale from the first frame', async () => {
      const { page } = await pageWithoutStream(browser, base);
      await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.timing.firstFixDrawnMs !== null);
      // planMarkers is what the last frame drew; no stream means the first frame's fixes.
      const s = await page.evaluate(() => ({ markers: window.uwbfuse.planMarkers, origin: window.uwbfuse.timing.firstFixOrigin,
        state: document.getElementById('conn-state').dataset.state }));
      assert.equal(s.origin, 'rest');
      assert.ok(s.markers.length > 0, 'the last fixes are on the plan');
      assert.ok(s.markers.every((m) => m.look === 'stale'), `old fixes are drawn stale: ${s.markers.map((m) => m.look)}`);
      assert.notEqual(s.state, 'live');
      await page.context().close();
    });
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
