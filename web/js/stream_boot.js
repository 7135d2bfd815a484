// The stream started before the rest of the page: index.html runs this module on its own (async),
// so the stream's worker starts up (its slowest step: a thread and its own module loads, about a
// second on the busy 2-core test machine) and connects while the page's other modules still load
// and run. Messages it sends meanwhile are kept, in order, for stream_client.js, which adopts the
// worker once main.js starts the stream. Where a module worker cannot start, nothing happens here
// and stream_client.js falls back as before.
import { adoptTokenFromUrl, streamUrl } from './api.js';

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

// The early stream, once: {worker, pending (messages so far, oldest first), url}, or null.
export function takeEarlyStream() {
  const e = early;
  early = null;
  return e;
}
