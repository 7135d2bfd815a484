// Browser test of the moved-anchor alarm on the dashboard (docs/commissioning.md): a ceiling-cart
// recording from `uwbfuse simulate`, and a copy in which anchor A1 moved by (0.2, -0.2, 0) m at
// t = 60 s (every anchor-to-anchor range touching A1 changed by the geometry's difference), each
// fed to the real server as a `jsonl@file:` source (`serve --config`). With the moved one the
// page must show the alarm banner naming A1, its displacement and the re-survey advice, and the
// System panel must say A1 moved; with the clean one, no banner.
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
import { CHROMIUM_ARGS } from './browser_env.mjs';

const MOVE_T = 60;            // s
const MOVE = [0.2, -0.2, 0];  // m

// Writes clean.jsonl and moved.jsonl and a configuration for each; returns their paths.
function recordings(bin, tmp) {
  const clean = path.join(tmp, 'clean.jsonl');
  execFileSync(bin, ['simulate', '--scenario', 'ceiling-cart', '--seed', '3', '--duration', '200', '--imu', 'off', '--out', clean],
    { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] });
  const anchors = {};
  const out = [];
  for (const line of fs.readFileSync(clean, 'utf8').split('\n')) {
    if (!line) continue;
    const m = JSON.parse(line);
    if (m.type === 'anchor') anchors[m.id] = [m.x, m.y, m.z];
    if (m.type === 'anchor_range' && m.t >= MOVE_T && (m.from === 'A1' || m.to === 'A1')) {
      const a = anchors.A1, b = anchors[m.from === 'A1' ? m.to : m.from];
      const moved = a.map((v, i) => v + MOVE[i]);
      m.d = Math.round((m.d + Math.hypot(...moved.map((v, i) => v - b[i])) - Math.hypot(...a.map((v, i) => v - b[i]))) * 1000) / 1000;
      out.push(JSON.stringify(m));
    } else {
      out.push(line);
    }
  }
  const moved = path.join(tmp, 'moved.jsonl');
  fs.writeFileSync(moved, out.join('\n') + '\n');
  const config = (file, name) => {
    const p = path.join(tmp, `${name}.json`);
    fs.writeFileSync(p, JSON.stringify({
      anchors: Object.entries(anchors).map(([id, [x, y, z]]) => ({ id, x, y, z })),
      tags: [{ id: 'T0' }],
      sources: [{ name: 'rec', parser: 'jsonl', transport: `file:${file}` }],
    }));
    return p;
  };
  return { clean: config(clean, 'clean'), moved: config(moved, 'moved') };
}

async function healthOf(port) {
  return (await fetch(`http://127.0.0.1:${port}/api/v1/health`)).json();
}

// Until the recording is in: its last ~19 s wait in the reorder buffer for the run clock.
async function waitForRecording(port) {
  const deadline = Date.now() + 60000;
  for (;;) {
    const h = await healthOf(port);
    if (h.sources[0].state === 'finished' && h.anchor_monitor.t_s > 170) return h;
    if (Date.now() > deadline) throw new Error(`recording not in after 60 s: ${JSON.stringify(h.anchor_monitor)}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

test('the moved-anchor alarm on the dashboard', { timeout: 120000 }, async (t) => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-moved-'));
  const configs = recordings(bin, tmp);
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const pageErrors = [];
  // The dashboard of a server on `config`, once the recording is in and the page has polled health.
  const open = async (name, config) => {
    const server = await startServer({ bin, db: path.join(tmp, `${name}.db`), sim: false, extraArgs: ['--config', config] });
    const health = await waitForRecording(server.port);
    const page = await (await browser.newContext({ viewport: { width: 1280, height: 900 } })).newPage();
    page.setDefaultTimeout(15000);
    page.on('pageerror', (e) => pageErrors.push(e.message));
    await page.goto(`http://127.0.0.1:${server.port}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => [...document.querySelectorAll('#health dt')].some((dt) => dt.textContent === 'anchors'));
    return { server, page, health };
  };
  const systemItem = (page, label) => page.evaluate((l) => {
    const dt = [...document.querySelectorAll('#health dt')].find((d) => d.textContent === l);
    return dt.nextElementSibling.textContent;
  }, label);
  const systemAnchors = (page) => systemItem(page, 'anchors');
  try {
    await t.test('moved: the banner names A1, its displacement and the re-survey', async () => {
      const { server, page, health } = await open('moved', configs.moved);
      try {
        assert.equal(health.status, 'degraded');
        assert.equal(health.anchor_monitor.moved_anchor.id, 'A1');
        await page.waitForSelector('#anchor-alarm', { state: 'visible' });
        const text = await page.textContent('#anchor-alarm');
        assert.match(text, /^Moved anchor: anchor A1 appears to have moved by 0\.2\d m \(pairs A1-A\d [+-]0\.\d\d m/);
        assert.match(text, /re-survey the site \(docs\/commissioning\.md\)/);
        assert.equal(await page.getAttribute('#anchor-alarm', 'role'), 'alert');
        assert.match(await systemAnchors(page), /^alarm · A1 moved 0\.2\d m$/);
        // The server's verdict heads the System panel, with its reason.
        assert.match(await systemItem(page, 'status'), /^degraded · anchor A1 appears to have moved by 0\.2\d m/);
      } finally {
        await page.context().close();
        await stopServer(server);
      }
    });

    await t.test('clean: no banner, the System panel says ok', async () => {
      const { server, page, health } = await open('clean', configs.clean);
      try {
        assert.equal(health.status, 'ok');
        assert.equal(health.anchor_monitor.state, 'ok');
        assert.match(await systemAnchors(page), /^ok · 10 pairs · common bias 0\.0\d\d m$/);
        assert.equal(await systemItem(page, 'status'), 'ok');
        assert.equal(await page.isVisible('#anchor-alarm'), false);
        assert.equal(await page.textContent('#anchor-alarm'), '');
      } finally {
        await page.context().close();
        await stopServer(server);
      }
    });
    assert.deepEqual(pageErrors, []);
  } finally {
    await browser.close();
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
