// A short smoke run of the browser benchmark (bench_dashboard.mjs): 100 tags at 10 Hz over a real
// WebSocket for 3 s. It checks that the feed reaches the page and every tag is rendered, and that
// frames are measured; the frame-time target itself is judged by the full run (README, Benchmarks),
// not here, on a machine shared with other work.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import fs from 'node:fs';
import { runBenchmark } from './bench_dashboard.mjs';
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
