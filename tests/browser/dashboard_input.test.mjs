// Browser test of how the dashboard shares input with the page: the mouse
// wheel over a plan scrolls the page unless the plan was clicked or Ctrl/⌘ is held (and the plan
// says so); on a phone one finger scrolls the page over a plan and two fingers pinch-zoom it;
// deleting a reference point asks first, in the page; the header and section bar stay on screen
// and mark the section in view.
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

const ARTIFACTS = path.join(repoRoot, 'tests', 'browser', 'artifacts');

const centreOf = (page, selector) => page.$eval(selector, (e) => {
  const r = e.getBoundingClientRect();
  return { x: r.left + r.width / 2, y: r.top + r.height / 2, w: r.width, h: r.height };
});

test('dashboard input: wheel, touch, confirmation, sticky sections', { timeout: 120000 }, async (t) => {
  const bin = serverBinary();
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  assert.ok(fs.existsSync(executablePath), `chromium not found at ${executablePath} (set CHROMIUM)`);
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-input-'));
  const db = path.join(tmp, 't.db');
  let server = null, browser = null;
  const consoleErrors = [];
  try {
    browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
    const watch = (page) => {
      page.setDefaultTimeout(15000);
      page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(`console: ${m.text()}`); });
      page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
    };
    // Each step sets up what it needs, so one failing does not skip the others.
    const step = (name, fn) => t.test(name, fn);

    server = await startServer({ bin, db, speed: 20 });
    const base = `http://127.0.0.1:${server.port}/`;
    const desktop = await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1 });
    const page = await desktop.newPage();
    watch(page);
    await page.goto(base, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live' && window.uwbfuse.worldToPlanPx(0, 0));
    const scrollY = () => page.evaluate(() => window.scrollY);
    const zoom = () => page.evaluate(() => window.uwbfuse.zoom);
    const toTop = () => page.evaluate(() => { window.scrollTo(0, 0); document.activeElement.blur?.(); });

    await step('wheel over the live plan scrolls the page, not the plan; the plan says how to zoom', async () => {
      await toTop();
      const c = await centreOf(page, '#plan');
      await page.mouse.move(c.x, c.y);
      await page.mouse.wheel(0, 300);
      await page.waitForFunction(() => window.scrollY > 0, null, { timeout: 5000 });
      await sleep(200);
      assert.equal(await zoom(), 1, 'the plan did not zoom');
      // After an ignored wheel the hint is shown (the pointer may be off the plan by now: the page moved).
      const hint = await page.$eval('#plan-hint', (e) => ({ text: e.textContent, shown: getComputedStyle(e).opacity > 0.5 && !e.hidden }));
      assert.match(hint.text, /Ctrl.*wheel.*click to zoom/i);
      assert.ok(hint.shown, 'the hint is visible after an ignored wheel');
    });

    await step('Ctrl + wheel over the live plan zooms and leaves the page where it was', async () => {
      await toTop();
      const c = await centreOf(page, '#plan');
      await page.mouse.move(c.x, c.y);
      await page.keyboard.down('Control');
      await page.mouse.wheel(0, -300);
      await page.keyboard.up('Control');
      await page.waitForFunction(() => window.uwbfuse.zoom > 1, null, { timeout: 5000 });
      await sleep(200);
      assert.equal(await scrollY(), 0, 'the page did not scroll');
      await page.click('#plan-reset');
    });

    await step('after a click the wheel zooms the plan; Escape or leaving the plan gives the wheel back', async () => {
      await toTop();
      const c = await centreOf(page, '#plan');
      await page.mouse.click(c.x, c.y);
      await page.mouse.wheel(0, -300);
      await page.waitForFunction(() => window.uwbfuse.zoom > 1, null, { timeout: 5000 });
      await sleep(200);
      assert.equal(await scrollY(), 0, 'the page did not scroll while the plan is active');
      // Escape: the wheel scrolls again.
      await page.keyboard.press('Escape');
      const z = await zoom();
      await page.mouse.wheel(0, 200);
      await page.waitForFunction(() => window.scrollY > 0, null, { timeout: 5000 });
      assert.equal(await zoom(), z, 'no zoom after Escape');
      // Click again, leave the plan and come back: the wheel scrolls.
      await toTop();
      await page.mouse.click(c.x, c.y);
      await page.mouse.move(5, 5, { steps: 3 });
      await page.mouse.move(c.x, c.y, { steps: 3 });
      await page.mouse.wheel(0, 200);
      await page.waitForFunction(() => window.scrollY > 0, null, { timeout: 5000 });
      assert.equal(await zoom(), z, 'no zoom after the pointer left the plan');
      await page.click('#plan-reset');
    });

    await step('the history plan follows the same rule', async () => {
      // The history plan in the middle of the viewport, with page above and below to scroll.
      await page.evaluate(() => document.getElementById('hist-plan').scrollIntoView({ block: 'center' }));
      await page.waitForFunction(() => window.uwbfuse.historyWorldToPx(0.6, 0.6));
      const at = () => page.evaluate(() => window.uwbfuse.historyWorldToPx(0.6, 0.6));
      const c = await centreOf(page, '#hist-plan');
      assert.ok(c.y > 0 && c.y < 900, `the history plan is in view (centre at ${c.y} px)`);
      const p0 = await at(), y0 = await scrollY();
      await page.mouse.move(c.x, c.y);
      await page.mouse.wheel(0, 200);
      await page.waitForFunction((y) => window.scrollY !== y, y0, { timeout: 5000 });
      await sleep(200);
      assert.deepEqual(await at(), p0, 'a plain wheel does not zoom the history plan');
      const c1 = await centreOf(page, '#hist-plan');
      await page.mouse.move(c1.x, c1.y);
      const y1 = await scrollY();
      await page.keyboard.down('Control');
      await page.mouse.wheel(0, -300);
      await page.keyboard.up('Control');
      await page.waitForFunction((p) => {
        const q = window.uwbfuse.historyWorldToPx(0.6, 0.6);
        return Math.abs(q[0] - p[0]) > 1 || Math.abs(q[1] - p[1]) > 1;
      }, p0, { timeout: 5000 });
      assert.equal(await scrollY(), y1, 'Ctrl + wheel does not scroll the page');
    });

    await step('phone: one finger over the plan scrolls the page, two fingers pinch-zoom it', async () => {
      const phone = await browser.newContext({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 2, hasTouch: true, isMobile: true });
      const pp = await phone.newPage();
      watch(pp);
      await pp.goto(base, { waitUntil: 'load' });
      await pp.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live' && window.uwbfuse.worldToPlanPx(0, 0));
      for (const id of ['plan', 'hist-plan']) {
        const ta = await pp.$eval(`#${id}`, (e) => getComputedStyle(e).touchAction);
        assert.match(ta, /pan-y|manipulation|auto/, `#${id} lets the browser scroll the page vertically (touch-action: ${ta})`);
      }
      const cdp = await phone.newCDPSession(pp);
      // One finger dragged up from the middle of the plan (CDP touches go through the browser's
      // gesture recognition and touch-action, as a finger's would).
      const c = await centreOf(pp, '#plan');
      const before = await pp.evaluate(() => window.uwbfuse.worldToPlanPx(0.6, 0.6));
      assert.equal(await pp.evaluate(([x, y]) => document.elementFromPoint(x, y).id, [c.x, c.y + 100]), 'plan', 'the finger lands on the plan');
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: [{ x: c.x, y: c.y + 100 }] });
      for (let dy = 10; dy <= 250; dy += 10) {
        await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: [{ x: c.x, y: c.y + 100 - dy }] });
        await sleep(16);
      }
      // Hold still before lifting the finger, so no fling keeps scrolling into the next check.
      for (let i = 0; i < 5; i++) {
        await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: [{ x: c.x, y: c.y - 150 }] });
        await sleep(50);
      }
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
      await pp.waitForFunction(() => window.scrollY > 50, null, { timeout: 5000 });
      assert.equal(await pp.evaluate(() => window.uwbfuse.zoom), 1, 'one finger does not zoom the plan');
      const after = await pp.evaluate(() => window.uwbfuse.worldToPlanPx(0.6, 0.6));
      assert.ok(Math.abs(after[0] - before[0]) < 1 && Math.abs(after[1] - before[1]) < 1, 'one finger does not pan the plan');
      // Two fingers spreading apart over the plan: it zooms, the page stays.
      // Back to the top, and wait until the page is still there.
      for (let i = 0; ; i++) {
        await pp.evaluate(() => window.scrollTo(0, 0));
        await sleep(300);
        if (await pp.evaluate(() => window.scrollY) === 0) break;
        assert.ok(i < 15, 'the page comes to rest at the top');
      }
      const p = await centreOf(pp, '#plan');
      const touches = (d) => [{ x: p.x - d, y: p.y, id: 1 }, { x: p.x + d, y: p.y, id: 2 }];
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: touches(30) });
      for (let d = 40; d <= 120; d += 10) {
        await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: touches(d) });
        await sleep(16);
      }
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
      await sleep(300);
      const z = await pp.evaluate(() => window.uwbfuse.zoom);
      assert.ok(z > 2 && z < 6, `spreading two fingers from 60 to 240 px zooms about 4× (zoom ${z})`);
      assert.equal(await pp.evaluate(() => window.scrollY), 0, 'the pinch did not scroll the page');
      await pp.screenshot({ path: path.join(ARTIFACTS, 'input-phone-pinch.png') });
      await phone.close();
    });

    const createToken = (role) => execFileSync(bin, ['token', 'create', '--role', role, '--db', db], { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] })
      .toString().match(/uwbf_[A-Za-z0-9_-]{43}/)[0];
    const points = async () => (await (await fetch(`${base}api/v1/reference-points`)).json()).reference_points;

    await step('deleting a reference point asks in the page; Cancel keeps it, confirming deletes it', async () => {
      await page.fill('#admin-token', createToken('admin'));
      await page.click('#token-form button[type="submit"]');
      const before = await points();
      const victim = before[0];
      const row = `#points-edit tr[data-point="${victim.id}"]`;
      await page.locator(row).scrollIntoViewIfNeeded();
      let dialogs = 0;
      page.on('dialog', (d) => { dialogs++; d.dismiss(); });
      await page.click(`${row} button:has-text("Delete")`);
      const dlg = page.locator('#confirm-dialog');
      await dlg.waitFor({ state: 'visible', timeout: 3000 });
      const text = await dlg.textContent();
      assert.ok(text.includes(`point ${victim.id}`) && text.includes(victim.name), `the question names the point: "${text}"`);
      assert.equal(await page.evaluate(() => document.activeElement.textContent.trim()), 'Cancel', 'Cancel has the focus');
      await page.click('#confirm-dialog button:has-text("Cancel")');
      await dlg.waitFor({ state: 'hidden', timeout: 3000 });
      await sleep(300);
      assert.deepEqual(await points(), before, 'Cancel leaves every point as it was');
      assert.ok(await page.isVisible(row), 'the row is still there');
      // Escape cancels too.
      await page.click(`${row} button:has-text("Delete")`);
      await dlg.waitFor({ state: 'visible', timeout: 3000 });
      await page.keyboard.press('Escape');
      await dlg.waitFor({ state: 'hidden', timeout: 3000 });
      await sleep(300);
      assert.deepEqual(await points(), before, 'Escape leaves every point as it was');
      // Confirming deletes it.
      await page.click(`${row} button:has-text("Delete")`);
      await dlg.waitFor({ state: 'visible', timeout: 3000 });
      await page.screenshot({ path: path.join(ARTIFACTS, 'input-confirm.png') });
      await page.click('#confirm-dialog button:has-text("Delete point")');
      await page.waitForFunction(() => /Delete point \d+: deleted/.test(document.getElementById('admin-status').textContent));
      const after = await points();
      assert.ok(!after.some((q) => q.id === victim.id), 'the point is gone');
      await page.waitForSelector(row, { state: 'detached', timeout: 5000 }); // and so is its row
      assert.equal(after.length, before.length - 1, 'only that point');
      assert.equal(dialogs, 0, 'no window.confirm');
    });

    // The header and the section bar, both sticky (they may be one box or two).
    const barBox = (pg) => pg.evaluate(() => {
      const nav = document.querySelector('nav.sections').getBoundingClientRect();
      const head = document.querySelector('header.topbar').getBoundingClientRect();
      const cs = getComputedStyle(document.querySelector('nav.sections'));
      return { navTop: nav.top, navBottom: nav.bottom, headTop: head.top, top: Math.min(nav.top, head.top),
        bottom: Math.max(nav.bottom, head.bottom), visible: cs.visibility !== 'hidden' && cs.display !== 'none' && nav.height > 0,
        innerH: window.innerHeight, current: [...document.querySelectorAll('nav.sections a[aria-current="true"]')].map((a) => a.getAttribute('href')) };
    });

    await step('the header and section bar stay in view and mark the section in view', async () => {
      await toTop();
      await sleep(300);
      assert.deepEqual((await barBox(page)).current, ['#plan-title'], 'Live is current at the top');
      for (const [link, heading] of [['History', '#history-title'], ['IMU tools', '#imu-title'], ['Accuracy', '#accuracy-title']]) {
        await page.click(`nav.sections a:has-text("${link}")`);
        await page.waitForFunction((h) => document.querySelector(`nav.sections a[href="${h}"]`).getAttribute('aria-current') === 'true', heading, { timeout: 5000 });
        const b = await barBox(page);
        assert.ok(await scrollY() > 500, 'the page scrolled');
        assert.ok(b.visible && b.navTop >= 0 && b.navBottom <= b.innerH && b.headTop >= 0, `the bars are in view (${JSON.stringify(b)})`);
        assert.deepEqual(b.current, [heading], `only ${link} is current`);
        // The heading the link jumps to is not hidden under the bar.
        const top = await page.$eval(heading, (e) => e.getBoundingClientRect().top);
        assert.ok(top >= b.bottom - 1, `${heading} top ${top} px is below the bar (bottom ${b.bottom} px)`);
      }
      // Scrolling by hand (no click) moves the mark as well.
      await page.evaluate(() => window.scrollTo(0, document.documentElement.scrollHeight));
      await page.waitForFunction(() => document.querySelector('nav.sections a[href="#admin-title"]').getAttribute('aria-current') === 'true', null, { timeout: 5000 });
      assert.deepEqual((await barBox(page)).current, ['#admin-title']);
    });

    await step('phone: the sticky bar stays compact (at most 20 % of the viewport)', async () => {
      await page.setViewportSize({ width: 390, height: 844 });
      await sleep(500);
      await page.evaluate(() => window.scrollTo(0, 2500));
      await sleep(400);
      const b = await barBox(page);
      assert.ok(b.visible && b.top >= 0, `in view after scrolling (${JSON.stringify(b)})`);
      assert.ok(b.bottom - b.top <= 0.2 * b.innerH, `the bar takes ${b.bottom - b.top} px of ${b.innerH} px`);
      const { scrollW, innerW } = await page.evaluate(() => ({ scrollW: document.documentElement.scrollWidth, innerW: window.innerWidth }));
      assert.ok(scrollW <= innerW + 1, `page width ${scrollW} px fits ${innerW} px`);
      await page.screenshot({ path: path.join(ARTIFACTS, 'input-phone-sticky.png') });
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
