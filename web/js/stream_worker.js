// Module worker: the WebSocket, its reconnects and the decoding of every message run here, off
// the page's main thread; the page gets batches of validated fixes (fix_batcher.js) and the
// connection state, in the order they happened.
//   page -> worker: { cmd: 'start', url } | { cmd: 'retry', url } | { cmd: 'stop' }
//   ('retry': a new address, the tab's token having changed; try it at once)
//   worker -> page: { kind: 'batch', batch } | { kind: 'state', state } | { kind: 'open' }

import { FixStream } from './stream.js';
import { FixBatcher } from './fix_batcher.js';

const batcher = new FixBatcher((batch) => postMessage({ kind: 'batch', batch }));
let stream = null;

onmessage = ({ data }) => {
  if (data.cmd === 'start' && !stream) {
    stream = new FixStream(data.url, {
      onText: (text) => batcher.push(text),
      onState: (state) => { batcher.flush(); postMessage({ kind: 'state', state }); },
      onOpen: () => { batcher.flush(); postMessage({ kind: 'open' }); },
    });
    stream.start();
  } else if (data.cmd === 'retry' && stream) {
    stream.url = data.url;
    stream.retryNow();
  } else if (data.cmd === 'stop' && stream) {
    batcher.flush();
    stream.stop();
    stream = null;
  }
};
