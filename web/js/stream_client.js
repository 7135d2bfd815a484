// The page's end of the fix stream: runs FixStream and the decoding in a module worker
// (stream_worker.js) and falls back to the same code on the main thread where a module worker
// cannot be started. Callbacks: onBatch(batch) (fix_batcher.js), onState(state), onOpen().
// retryNow(url): connect again at once, to `url` from now on (the tab's token changed).

import { FixStream } from './stream.js';
import { FixBatcher } from './fix_batcher.js';
import { takeEarlyStream } from './stream_boot.js';

export function startFixStream(url, { onBatch, onState, onOpen }) {
  performance.mark('uwbfuse:stream-start'); // for the first-paint benchmark: main.js ran up to here
  // The stream stream_boot.js started early (once), or a worker made now.
  const early = takeEarlyStream();
  let worker = early ? early.worker : null;
  try {
    worker ??= new Worker(new URL('./stream_worker.js', import.meta.url), { type: 'module' });
  } catch {
    worker = null;
  }
  if (worker) {
    const deliver = (data) => {
      if (data.kind === 'batch') onBatch(data.batch);
      else if (data.kind === 'state') onState(data.state);
      else if (data.kind === 'open') onOpen();
    };
    worker.onmessage = ({ data }) => deliver(data);
    worker.onerror = (ev) => { console.error(`stream worker: ${ev.message}`); };
    if (!early) worker.postMessage({ cmd: 'start', url });
    else {
      // What came before the page was ready, first: a microtask runs before any newer message
      // (a task), and after the caller has finished setting up.
      queueMicrotask(() => { for (const data of early.pending.splice(0)) deliver(data); });
      if (early.url !== url) worker.postMessage({ cmd: 'retry', url });
    }
    return {
      inWorker: true,
      stop: () => worker.postMessage({ cmd: 'stop' }),
      retryNow: (next) => worker.postMessage({ cmd: 'retry', url: next }),
    };
  }
  const batcher = new FixBatcher(onBatch);
  const stream = new FixStream(url, {
    onText: (text) => batcher.push(text),
    onState: (s) => { batcher.flush(); onState(s); },
    onOpen: () => { batcher.flush(); onOpen(); },
  });
  stream.start();
  return {
    inWorker: false,
    stop: () => stream.stop(),
    retryNow: (next) => { stream.url = next; stream.retryNow(); },
  };
}
