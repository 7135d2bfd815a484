// The stream started before the rest of the page: index.html runs this module on its own (async),
// so the stream's worker starts up (its slowest step: a thread and its own module loads, about a
// second on the busy 2-core test machine) and connects while the page's other modules still load
// and run. Messages it sends meanwhile are kept, in order, for stream_client.js, which adopts the
// worker once main.js starts the stream. Where a module worker cannot start, nothing happens here
// and stream_client.js falls back as before.
//
// The plan's data is asked for here too, at the same time: the anchors, the reference points,
// each tag's last fix (/api/v1/tags) and the server's clock (/api/v1/health, so the last fixes
// get their real age). main.js draws them before the stream has opened; the stream's fixes
// replace them (fix_state.js: a fix of an earlier connection always yields).
import { adoptTokenFromUrl, streamUrl, api } from './api.js';

let early = null;
adoptTokenFromUrl(); // `?token=` becomes the tab's token before the stream's address is made
try {
  const worker = new Worker(new URL('./stream_worker.js', import.meta.url), { type: 'module' });
  const pending = [];
  worker.onmessage = ({ data }) => pending.push(data);
  const url = streamUrl();
  worker.postMessage({ cmd: 'start', url });
  early = { worker, pending, url };
} catch {
  early = null;
}

const sentAt = Date.now();
let planData = Promise.allSettled([api.anchors(), api.referencePoints(), api.tags(),
  api.health().then((health) => ({ health, sentAt, receivedAt: Date.now() }))]);

// The early stream, once: {worker, pending (messages so far, oldest first), url}, or null.
export function takeEarlyStream() {
  const e = early;
  early = null;
  return e;
}

// The plan's data asked for at load, once: a promise of Promise.allSettled's answers for
// [anchors, reference points, tags, {health, sentAt, receivedAt}], or null if taken already.
export function takeEarlyPlanData() {
  const p = planData;
  planData = null;
  return p;
}
