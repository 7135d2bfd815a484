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

test('first-paint benchmark smoke: one load of the real server draws a fix and times it', { timeout: 90000 }, async () => {
  const r = await runFirstPaint({ loads: 1 });
  for (const k of ['cold', 'warm']) {
    const { fcp_ms: fcp, stream_open_ms: open, first_fix_ms: fix } = r[k];
    assert.ok(fcp.median > 0 && open.median > 0, `${k}: FCP ${fcp.median} ms and stream open ${open.median} ms measured`);
    assert.ok(fix.median >= open.median, `${k}: the first fix (${fix.median} ms) is drawn after the stream opened (${open.median} ms)`);
  }
  // A warm reload revalidates the files (ETag -> 304 without the body): far fewer bytes.
  assert.ok(r.warm.transfer_kb.median < r.cold.transfer_kb.median / 2,
    `warm ${r.warm.transfer_kb.median.toFixed(1)} kB vs cold ${r.cold.transfer_kb.median.toFixed(1)} kB`);
  assert.deepEqual(r.page_errors, []);
});
