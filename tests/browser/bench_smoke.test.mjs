// A short smoke run of the browser benchmark (bench_dashboard.mjs): 100 tags at 10 Hz over a real
// WebSocket for 3 s. It checks that the feed reaches the page and every tag is rendered, and that
// frames are measured; the frame-time target itself is judged by the full run (README, Benchmarks),
// not here, on a machine shared with other work.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import fs from 'node:fs';
import { runBenchmark } from './bench_dashboard.mjs';
import { runFirstPaint } from './bench_first_paint.mjs';
import { repoRoot } from './server_process.mjs';

test('browser benchmark smoke: 100 tags at 10 Hz reach the plan', { timeout: 60000 }, async () => {
  const artifacts = path.join(repoRoot, 'tests', 'browser', 'artifacts');
  fs.mkdirSync(artifacts, { recursive: true });
  const r = await runBenchmark({ seconds: 3, warmupS: 1, screenshot: path.join(artifacts, 'bench-100-tags.png') });
  assert.equal(r.tags_shown, 100, 'every tag is in the live state');
  assert.ok(r.frames >= 5, `animation frames were measured (${r.frames})`);
  assert.ok(r.plan_draws >= 2, `the plan was redrawn while fixes arrived (${r.plan_draws})`);
  assert.ok(r.fixes_per_s > 200, `fixes arrive over the WebSocket (${r.fixes_per_s.toFixed(0)}/s of 2000/s sent)`);
  assert.match(r.rate_text, /^\d+(\.\d)? msg\/s$/);
  assert.deepEqual(r.console_errors, []);
});

// Every figure of a load is waited for by the benchmark itself (the stream may open seconds late
// on a loaded machine), so none may be missing here; the 1 s target is the benchmark's output,
// not a check of this test.
test('first-paint benchmark smoke: one load of the real server draws a fix and times it', { timeout: 240000 }, async () => {
  const r = await runFirstPaint({ loads: 1, waitMs: 60000 });
  for (const [k, loads] of [['cold', r.cold_loads], ['warm', r.warm_loads]]) {
    assert.equal(loads.length, 1, `${k}: one load`);
    const { fcp_ms: fcp, first_fix_ms: fix, first_fix_origin: origin, stream_open_ms: open, first_stream_fix_ms: streamFix } = loads[0];
    assert.ok(fcp > 0, `${k}: FCP measured (${fcp} ms)`);
    assert.ok(open > 0, `${k}: stream open measured (${open} ms)`);
    assert.ok(streamFix >= open, `${k}: the first stream fix (${streamFix} ms) is drawn after the stream opened (${open} ms)`);
    assert.ok(fix > 0 && fix <= streamFix, `${k}: the first fix (${fix} ms) is drawn no later than the first stream fix (${streamFix} ms)`);
    assert.ok(['rest', 'stream'].includes(origin), `${k}: the first fix's origin is known (${origin})`);
    if (origin === 'stream') assert.equal(fix, streamFix, `${k}: a first fix from the stream is the first stream fix`);
  }
  // A warm reload revalidates the files (ETag -> 304 without the body): far fewer bytes.
  assert.ok(r.warm.transfer_kb.median < r.cold.transfer_kb.median / 2,
    `warm ${r.warm.transfer_kb.median.toFixed(1)} kB vs cold ${r.cold.transfer_kb.median.toFixed(1)} kB`);
  assert.deepEqual(r.page_errors, []);
});
