// Browser test of the dashboard's download names against the real server:
// the history CSV is saved as uwbfuse-run<id>-<tag>-<source>-<time>.csv with only the parts the
// selection has, the time local with its zone offset (the page runs in Asia/Kolkata, +05:30, so
// a missing or wrong offset shows), and the file holds that selection.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS, sleep } from './browser_env.mjs';
import { waitForRunStopped } from './rest_reads.mjs';

// Epoch ms as the page should write it in Asia/Kolkata (UTC+05:30 all year): 20261224T1015+0530.
function kolkataStamp(ms) {
  const d = new Date(ms + 5.5 * 3600e3);
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getUTCFullYear()}${p(d.getUTCMonth() + 1)}${p(d.getUTCDate())}T${p(d.getUTCHours())}${p(d.getUTCMinutes())}+0530`;
}

test('downloads are named by the selection', { timeout: 60000 }, async () => {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-dl-'));
  let server = null, browser = null;
  const errors = [];
  try {
    server = await startServer({ bin, db: path.join(tmp, 't.db'), speed: 20 });
    const base = `http://127.0.0.1:${server.port}/`;
    browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
    const context = await browser.newContext({ viewport: { width: 1280, height: 900 }, acceptDownloads: true, timezoneId: 'Asia/Kolkata' });
    const page = await context.newPage();
    page.setDefaultTimeout(15000);
    page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
    page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
    await page.goto(base, { waitUntil: 'load' });
    await page.waitForFunction(() => window.uwbfuse && window.uwbfuse.connection === 'live');
    const run = (await (await fetch(`${base}api/v1/runs`)).json()).runs.at(-1);
    await waitForRunStopped(base, run.id);
    // The last fixes may reach the database after the run is marked stopped: wait until the count
    // holds still, so that the downloads and the reads here see the same rows.
    const rows = async () => (await (await fetch(`${base}api/v1/fixes.csv?run=${run.id}`)).text()).split('\r\n').length;
    for (let prev = -1, n = await rows(); n !== prev; prev = n, n = await rows()) await sleep(1000);
    await page.waitForSelector(`#hist-run option[value="${run.id}"]`, { state: 'attached' });

    const download = async () => {
      const [d] = await Promise.all([page.waitForEvent('download'), page.click('#hist-csv')]);
      const file = path.join(tmp, `dl-${Date.now()}.csv`);
      await d.saveAs(file);
      return { name: d.suggestedFilename(), attr: await page.getAttribute('#hist-csv', 'download'),
        lines: fs.readFileSync(file, 'utf8').split('\r\n').filter(Boolean) };
    };
    const stored = async (q) => {
      const r = await fetch(`${base}api/v1/fixes.csv?${new URLSearchParams(q)}`);
      return (await r.text()).split('\r\n').filter(Boolean);
    };

    // A run, one tag, one source: every part, the time being the run's start.
    const tag = (await (await fetch(`${base}api/v1/tags`)).json()).tags[0].tag;
    await page.selectOption('#hist-run', String(run.id));
    await page.fill('#hist-tag', tag);
    await page.selectOption('#hist-source', 'fused');
    let got = await download();
    const want = `uwbfuse-run${run.id}-${tag}-fused-${kolkataStamp(run.started_ts)}.csv`;
    assert.equal(got.name, want, 'the saved file is named by run, tag, source and start time');
    assert.equal(got.attr, want, 'the link says the same name');
    assert.deepEqual(got.lines, await stored({ run: run.id, tag, source: 'fused' }), 'and holds that selection');
    assert.ok(got.lines.length > 10, `rows: ${got.lines.length - 1}`);

    // The whole run (both sources, every tag): only the run and its start.
    await page.fill('#hist-tag', '');
    await page.selectOption('#hist-source', '');
    got = await download();
    assert.equal(got.name, `uwbfuse-run${run.id}-${kolkataStamp(run.started_ts)}.csv`);
    assert.equal(got.lines.length, (await stored({ run: run.id })).length);

    // A time range and a tag that is no safe file name: the range's ends, the tag made safe.
    await page.selectOption('#hist-run', '');
    await page.fill('#hist-from', '2026-12-24T10:15');
    await page.fill('#hist-to', '2026-12-24T11:00');
    await page.fill('#hist-tag', 'a/b:c');
    await page.selectOption('#hist-source', 'uwb');
    got = await download();
    assert.equal(got.name, 'uwbfuse-a_b_c-uwb-20261224T1015+0530-to-20261224T1100+0530.csv');
    assert.equal(got.lines.length, 1, 'no fixes in that range: the header only');
    assert.deepEqual(errors, []);
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server, 'SIGTERM', 5000).catch(() => {});
    fs.rmSync(tmp, { recursive: true, force: true });
  }
});
