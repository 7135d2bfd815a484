// Browser benchmark: the dashboard rendering 100 tags at 10 Hz (both sources: 2000 msg/s) fed
// over a real WebSocket in the server's message format (feed_server.mjs), in Debian's headless
// Chromium. Frame times are the intervals between requestAnimationFrame callbacks during the
// measurement; a frame "over 16.7 ms" is one whose interval exceeds 16.7 ms (one 60 Hz frame)
// by more than the timer jitter (JITTER_MS), i.e. a frame the display would have missed.
//
// Run: node tests/browser/bench_dashboard.mjs [--seconds 20] [--tags 100] [--hz 10] [--off trails,ellipse] [--cpu] [--profile]
// (--cpu adds thread CPU time: the main thread per frame and the worker per message from a trace, every
// Chromium thread from /proc; see docs/dashboard.md.)
// (--profile adds the main thread's self time per function, from the DevTools CPU profiler.)
// (With --profile, PROFILE_LINES=<function name> also prints that function's samples by source line.)
// Prints one JSON line with the numbers (ms, %); the browser suite runs a 3 s smoke of it.
import fs from 'node:fs';
import { chromium } from 'playwright-core';
import { startFeed } from './feed_server.mjs';
import { chromiumThreads, cpuBetween } from './proc_cpu.mjs';
import { CHROMIUM_ARGS } from './browser_env.mjs';

export const FRAME_MS = 1000 / 60;
export const JITTER_MS = 1; // rAF timestamps of a steady 60 Hz loop wander by well under 1 ms

// The main thread's self time per function (ms, top 15) from a CDP CPU profile: where a frame goes.
function selfTimes(prof) {
  const byId = new Map(prof.nodes.map((n) => [n.id, n]));
  const ms = new Map();
  for (let i = 0; i < prof.samples.length; i++) {
    const n = byId.get(prof.samples[i]);
    const f = n.callFrame;
    const key = `${f.functionName || '(anon)'} ${f.url.split('/').pop()}:${f.lineNumber + 1}`;
    ms.set(key, (ms.get(key) || 0) + prof.timeDeltas[i] / 1000);
  }
  if (process.env.PROFILE_LINES) {
    const lines = new Map();
    for (const n of prof.nodes) if (n.callFrame.functionName === process.env.PROFILE_LINES) for (const t of n.positionTicks || []) lines.set(t.line, (lines.get(t.line) || 0) + t.ticks);
    console.error('ticks by line', JSON.stringify([...lines].sort((a, b) => b[1] - a[1]).slice(0, 10)));
  }
  return Object.fromEntries([...ms].sort((a, b) => b[1] - a[1]).slice(0, 15).map(([k, v]) => [k, Math.round(v)]));
}

// CPU time (thread time, not wall time: it does not grow when other processes take the cores)
// from a trace of the measurement: the page's main thread per second and per frame (the tasks
// from one BeginMainFrame to the next), and the stream worker's per message received.
function threadCpu(events, seconds, messages) {
  const names = new Map();
  for (const e of events) if (e.ph === 'M' && e.name === 'thread_name') names.set(`${e.pid}:${e.tid}`, e.args.name);
  const top = (thread) => {
    const out = [];
    let end = -Infinity;
    for (const e of events.filter((x) => x.ph === 'X' && names.get(`${x.pid}:${x.tid}`) === thread).sort((a, b) => a.ts - b.ts)) {
      if (e.ts < end) continue; // nested in the task before
      end = e.ts + (e.dur || 0);
      out.push(e);
    }
    return out;
  };
  const cpuMs = (list) => list.reduce((a, e) => a + (e.tdur ?? e.dur ?? 0), 0) / 1000;
  const main = top('CrRendererMain');
  const frameStarts = events.filter((e) => e.name === 'ProxyMain::BeginMainFrame' && names.get(`${e.pid}:${e.tid}`) === 'CrRendererMain').map((e) => e.ts).sort((a, b) => a - b);
  const frames = [];
  let cur = null, k = 0;
  for (const e of main) {
    while (k < frameStarts.length && frameStarts[k] < e.ts) k += 1;
    const isFrame = k < frameStarts.length && frameStarts[k] <= e.ts + (e.dur || 0);
    if (isFrame || cur === null) { cur = { ms: 0 }; frames.push(cur); }
    cur.ms += (e.tdur ?? e.dur ?? 0) / 1000;
  }
  const hasThreadTime = main.some((e) => e.tdur !== undefined);
  const worker = top('DedicatedWorker thread');
  const sorted = frames.map((f) => f.ms).sort((a, b) => a - b);
  return {
    main_ms_per_s: cpuMs(main) / seconds,
    main_ms_per_frame_p50: sorted[Math.floor(sorted.length / 2)] ?? null,
    main_ms_per_frame_p99: sorted[Math.floor(sorted.length * 0.99)] ?? null,
    frames_main_cpu_over_16_7ms_pct: (100 * sorted.filter((m) => m > FRAME_MS).length) / Math.max(1, sorted.length),
    worker_us_per_message: messages > 0 ? (1000 * cpuMs(worker)) / messages : null,
    thread_time: hasThreadTime, frames: sorted.length,
  };
}

export async function runBenchmark({ seconds = 20, tags = 100, hz = 10, warmupS = 2, layersOff = [], viewport = { width: 1600, height: 1000 }, screenshot = null, profile = false, cpu = false } = {}) {
  const feed = await startFeed({ tags, hz });
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  const browser = await chromium.launch({ executablePath, args: CHROMIUM_ARGS, timeout: 20000 });
  const errors = [];
  try {
    const page = await (await browser.newContext({ viewport, deviceScaleFactor: 1 })).newPage();
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`http://127.0.0.1:${feed.port}/`, { waitUntil: 'load' });
    await page.waitForFunction((n) => window.uwbfuse && Object.keys(window.uwbfuse.lastFix).length >= n, tags, { timeout: 15000 });
    for (const layer of layersOff) await page.uncheck(`input[data-layer="${layer}"]`);
    await page.waitForTimeout(warmupS * 1000);
    let cdp = null;
    if (profile) {
      cdp = await page.context().newCDPSession(page);
      await cdp.send('Profiler.enable');
      await cdp.send('Profiler.setSamplingInterval', { interval: 200 });
      await cdp.send('Profiler.start');
    }
    let trace = null;
    if (cpu) {
      trace = { cdp: await page.context().newCDPSession(page), events: [] };
      trace.cdp.on('Tracing.dataCollected', (d) => trace.events.push(...d.value));
      await trace.cdp.send('Tracing.start', { categories: 'toplevel,devtools.timeline,cc', transferMode: 'ReportEvents' });
    }
    const threadsBefore = cpu ? chromiumThreads(process.pid) : null;
    const before = await page.evaluate(() => ({ n: window.uwbfuse.fixesReceived, draws: window.uwbfuse.planDraws, st: window.uwbfuse.streamStats }));
    const frames = await page.evaluate((ms) => new Promise((resolve) => {
      const out = [];
      let last = null;
      const end = performance.now() + ms;
      const loop = (ts) => {
        if (last !== null) out.push(ts - last);
        last = ts;
        if (ts < end) requestAnimationFrame(loop); else resolve(out);
      };
      requestAnimationFrame(loop);
    }), seconds * 1000);
    const after = await page.evaluate(() => ({ n: window.uwbfuse.fixesReceived, draws: window.uwbfuse.planDraws, st: window.uwbfuse.streamStats,
      tags: Object.keys(window.uwbfuse.lastFix).length, rate: document.getElementById('msg-rate').textContent }));
    const threadsAfter = cpu ? chromiumThreads(process.pid) : null;
    let cpuStats;
    if (trace) {
      const done = new Promise((r) => trace.cdp.once('Tracing.tracingComplete', r));
      await trace.cdp.send('Tracing.end');
      await done;
      cpuStats = { ...threadCpu(trace.events, seconds, after.n - before.n), browser: cpuBetween(threadsBefore, threadsAfter, seconds) };
    }
    const hot = cdp ? selfTimes((await cdp.send('Profiler.stop')).profile) : undefined;
    if (screenshot) await page.screenshot({ path: screenshot });
    const sorted = [...frames].sort((a, b) => a - b);
    const q = (p) => sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))];
    const over = frames.filter((d) => d > FRAME_MS + JITTER_MS).length;
    const drawMs = after.draws.totalMs - before.draws.totalMs, draws = after.draws.count - before.draws.count;
    return {
      tags, hz, seconds, frames: frames.length, fps: frames.length / seconds,
      frame_ms: { p50: q(0.5), p95: q(0.95), p99: q(0.99), max: sorted[sorted.length - 1] },
      over_16_7ms_pct: (100 * over) / Math.max(1, frames.length),
      fixes_per_s: (after.n - before.n) / seconds, tags_shown: after.tags, rate_text: after.rate,
      plan_draws: draws, plan_draw_ms_mean: draws ? drawMs / draws : null, plan_draw_ms_max: after.draws.maxMs,
      // Per message: decoding in the stream worker, and the page's handling of each decoded fix.
      decode_us_per_msg: (1000 * (after.st.decodeMs - before.st.decodeMs)) / Math.max(1, after.st.messages - before.st.messages),
      handle_us_per_fix: (1000 * (after.st.handleMs - before.st.handleMs)) / Math.max(1, after.st.fixes - before.st.fixes),
      stream_in_worker: await page.evaluate(() => window.uwbfuse.streamInWorker),
      console_errors: errors, ...(hot ? { profile_self_ms: hot } : {}), ...(cpuStats ? { cpu: cpuStats } : {}),
    };
  } finally {
    await browser.close().catch(() => {});
    await feed.close();
  }
}

if (process.argv[1] && fs.realpathSync(process.argv[1]) === fs.realpathSync(new URL(import.meta.url).pathname)) {
  const arg = (name, dflt) => { const i = process.argv.indexOf(`--${name}`); return i > 0 ? Number(process.argv[i + 1]) : dflt; };
  const off = process.argv.indexOf('--off');
  const r = await runBenchmark({ seconds: arg('seconds', 20), tags: arg('tags', 100), hz: arg('hz', 10),
    layersOff: off > 0 ? process.argv[off + 1].split(',') : [], profile: process.argv.includes('--profile'), cpu: process.argv.includes('--cpu') });
  console.log(JSON.stringify(r));
  console.error(`${r.tags} tags at ${r.hz} Hz: ${r.frames} frames in ${r.seconds} s (${r.fps.toFixed(1)} fps), ` +
    `${r.over_16_7ms_pct.toFixed(2)} % over 16.7 ms (target <= 5 %), frame p50 ${r.frame_ms.p50.toFixed(2)} ms, ` +
    `p99 ${r.frame_ms.p99.toFixed(2)} ms, max ${r.frame_ms.max.toFixed(1)} ms; plan draw mean ${r.plan_draw_ms_mean?.toFixed(2)} ms; ` +
    `decode ${r.decode_us_per_msg.toFixed(1)} us/msg (worker), handling ${r.handle_us_per_fix.toFixed(1)} us/fix (page); ` +
    `${Math.round(r.fixes_per_s)} fixes/s received`);
  process.exitCode = r.console_errors.length ? 1 : 0;
}
