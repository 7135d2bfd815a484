// Reads from a real server's REST API that the browser tests compare the page against.

import { sleep } from './browser_env.mjs';

// Every stored fix of a selection (`filter`: the /api/v1/fixes parameters), following next_cursor.
export async function allFixesOverRest(base, filter) {
  const out = [];
  let cursor = null;
  for (;;) {
    const q = new URLSearchParams({ ...filter, limit: '10000', ...(cursor ? { cursor } : {}) });
    const body = await (await fetch(`${base}api/v1/fixes?${q}`)).json();
    out.push(...body.fixes);
    cursor = body.next_cursor;
    if (!cursor) return out;
  }
}

// Resolves once run `runId` has its stopped_ts (the simulated run ends by itself); throws after
// `timeoutMs`.
export async function waitForRunStopped(base, runId, timeoutMs = 60000) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    if ((await (await fetch(`${base}api/v1/runs/${runId}`)).json()).stopped_ts !== null) return;
    if (Date.now() > deadline) throw new Error(`run ${runId} did not stop within ${timeoutMs / 1000} s`);
    await sleep(500);
  }
}
