// First-paint benchmark: how long after navigation the dashboard shows live data, against the real
// `uwbfuse serve --sim paper` (its static files, its stream) in headless Chromium. Per page load:
//   fcp_ms          first contentful paint (Paint Timing API)
//   stream_start_ms main.js (its whole module graph) ran to the stream's start (a performance mark)
//   first_fix_ms    the first plan draw with a fix on it: "first paint of the plan with data"
//   first_fix_origin where that fix came from: 'rest' (a tag's last fix, /api/v1/tags, asked for
//                   at load) or 'stream'
//   stream_open_ms  the stream's WebSocket open (window.uwbfuse.timing)
//   first_stream_fix_ms the first plan draw with a fix from the stream
//   requests        the requests the load made, and the bytes transferred (Resource Timing)
//   cpu_ms          CPU time of every Chromium thread (new ones from 0) and of the server from
//                   navigation to the first stream fix drawn (/proc, 10 ms ticks): what the load costs, which
//                   does not grow when other processes take the cores as its wall time does
// all in ms since navigation start. `cold` loads use a fresh browser context (empty HTTP cache);
// `warm` loads reload in the same context (cached files, revalidated by ETag).
//
// Run: node tests/browser/bench_first_paint.mjs [--loads 7] [--web DIR]   (UWBFUSE_BIN as for the tests;
// --web: another dashboard to serve, e.g. an older checkout's web/ for a before/after comparison)
// Prints one JSON line: the median and max of each figure, cold and warm, how often each origin
// drew the first fix, every load's figures, and the load average.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { serverBinary, startServer, stopServer } from './server_process.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';
import { chromiumThreads } from './proc_cpu.mjs';

const TICK_MS = 10; // USER_HZ 100
const ticksOf = (pid) => {
  try { const f = fs.readFileSync(`/proc/${pid}/stat`, 'utf8').split(') ')[1].split(' '); return Number(f[11]) + Number(f[12]); } catch { return 0; }
};
// Chromium's threads by pid/tid and the server's process, in ticks.
const cpuNow = (serverPid) => ({ threads: chromiumThreads(process.pid), server: ticksOf(serverPid) });
const cpuSince = (a, b) => {
  let t = 0;
  for (const [k, v] of b.threads) t += v.ticks - (a.threads.get(k)?.ticks ?? 0);
  return TICK_MS * (t + b.server - a.server);
};

// A load is measured once the page has drawn a fix, the stream has opened and a fix from it is
// drawn: whichever comes last may take long on a loaded machine, so it is waited for (up to
// waitMs), not assumed to be there with the first fix.
async function oneLoad(page, url, reload, serverPid, waitMs) {
  const cpu0 = cpuNow(serverPid);
  if (reload) await page.reload({ waitUntil: 'load', timeout: waitMs });
  else await page.goto(url, { waitUntil: 'load', timeout: waitMs });
  await page.waitForFunction(() => {
    const t = window.uwbfuse && window.uwbfuse.timing;
    return Boolean(t) && t.firstFixDrawnMs !== null && t.streamOpenMs !== null && t.firstStreamFixDrawnMs !== null;
  }, null, { timeout: waitMs });
  const cpuMs = cpuSince(cpu0, cpuNow(serverPid));
  const t = await page.evaluate(() => {
    const fcp = performance.getEntriesByName('first-contentful-paint')[0];
    const res = performance.getEntriesByType('resource');
    return {
      fcp_ms: fcp ? fcp.startTime : null,
      stream_start_ms: performance.getEntriesByName('uwbfuse:stream-start')[0]?.startTime ?? null,
      first_fix_ms: window.uwbfuse.timing.firstFixDrawnMs,
      first_fix_origin: window.uwbfuse.timing.firstFixOrigin,
      stream_open_ms: window.uwbfuse.timing.streamOpenMs,
      first_stream_fix_ms: window.uwbfuse.timing.firstStreamFixDrawnMs,
      requests: res.length + 1,
      scripts: res.filter((r) => r.name.endsWith('.js')).length,
      transfer_kb: (res.reduce((a, r) => a + (r.transferSize || 0), 0) +
        (performance.getEntriesByType('navigation')[0]?.transferSize || 0)) / 1024,
    };
  });
  return { ...t, cpu_ms: cpuMs };
}

const stat = (loads, key) => {
  const v = loads.map((l) => l[key]).filter((x) => x !== null).sort((a, b) => a - b);
  return { median: v[Math.floor(v.length / 2)] ?? null, max: v[v.length - 1] ?? null };
};

// waitMs: how long one load may take to draw its first stream fix (the smoke test, on a loaded
// machine, gives it long).
export async function runFirstPaint({ loads = 7, web = undefined, waitMs = 20000 } = {}) {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-first-paint-'));
  // --speed 1: the paper scenario in real time, one tag at 10 Hz per source: an idle server.
  const server = await startServer({ bin, db: path.join(tmp, 'fp.db'), speed: 1, ...(web ? { web } : {}) });
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS, timeout: 20000 });
  const url = `http://127.0.0.1:${server.port}/`;
  const errors = [];
  const load1 = os.loadavg()[0];
  try {
    // A first load that is not counted: Chromium's own start (its first renderer, V8's caches).
    const warmup = await (await browser.newContext()).newPage();
    await oneLoad(warmup, url, false, server.proc.pid, waitMs);
    await warmup.context().close();
    const cold = [], warm = [];
    for (let i = 0; i < loads; i++) {
      const context = await browser.newContext({ viewport: { width: 1600, height: 1000 } });
      const page = await context.newPage();
      page.on('pageerror', (e) => errors.push(e.message));
      cold.push(await oneLoad(page, url, false, server.proc.pid, waitMs));
      warm.push(await oneLoad(page, url, true, server.proc.pid, waitMs));
      await context.close();
    }
    const summary = (list) => ({
      ...Object.fromEntries(['fcp_ms', 'stream_start_ms', 'first_fix_ms', 'stream_open_ms', 'first_stream_fix_ms', 'requests', 'scripts', 'transfer_kb', 'cpu_ms']
        .map((k) => [k, stat(list, k)])),
      first_fix_origin: Object.fromEntries(['rest', 'stream'].map((o) => [o, list.filter((l) => l.first_fix_origin === o).length])),
    });
    return { loads, cold: summary(cold), warm: summary(warm), cold_loads: cold, warm_loads: warm,
      load_average_1m: { before: load1, after: os.loadavg()[0] }, cpus: os.cpus().length, page_errors: errors };
  } finally {
    await browser.close().catch(() => {});
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
}

if (process.argv[1] && fs.realpathSync(process.argv[1]) === fs.realpathSync(new URL(import.meta.url).pathname)) {
  const i = process.argv.indexOf('--loads'), w = process.argv.indexOf('--web');
  const r = await runFirstPaint({ loads: i > 0 ? Number(process.argv[i + 1]) : 7, web: w > 0 ? path.resolve(process.argv[w + 1]) : undefined });
  console.log(JSON.stringify(r));
  const f = (s) => `${Math.round(s.median)} ms (max ${Math.round(s.max)})`;
  const origin = (s) => Object.entries(s.first_fix_origin).filter(([, n]) => n).map(([o, n]) => `${n} ${o}`).join(', ');
  const target = (s) => (s.first_fix_ms.max < 1000 ? 'every load under the 1 s target' : `over the 1 s target: max ${Math.round(s.first_fix_ms.max)} ms`);
  console.error(`first fix drawn: cold ${f(r.cold.first_fix_ms)} [${origin(r.cold)}; ${target(r.cold)}], warm ${f(r.warm.first_fix_ms)} ` +
    `[${origin(r.warm)}; ${target(r.warm)}]; stream open cold ${f(r.cold.stream_open_ms)}, first stream fix drawn cold ` +
    `${f(r.cold.first_stream_fix_ms)}; FCP cold ${f(r.cold.fcp_ms)}; ${r.cold.requests.median} requests ` +
    `(${r.cold.scripts.median} scripts); CPU to the first stream fix cold ${f(r.cold.cpu_ms)}; load average ${r.load_average_1m.before.toFixed(2)} on ${r.cpus} CPUs`);
  process.exitCode = r.page_errors.length ? 1 : 0;
}
