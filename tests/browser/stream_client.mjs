// A WebSocket client of /api/v1/stream (npm `ws`) that queues what arrives, so a test can wait for
// the next message matching a condition.
import WebSocket from 'ws';

export function openStream(url) {
  const ws = new WebSocket(url);
  const queue = [];     // {text, json} not yet taken
  const waiters = [];   // {pred, resolve}
  const received = [];  // every message, for the counts
  let closed = null;
  const closing = new Promise((resolve) => ws.once('close', (code, reason) => {
    closed = { code, reason: reason.toString() };
    resolve(closed);
  }));
  ws.on('message', (data, isBinary) => {
    const text = data.toString();
    const msg = { text, isBinary, json: JSON.parse(text) };
    received.push(msg);
    const w = waiters.findIndex((x) => x.pred(msg.json));
    if (w >= 0) waiters.splice(w, 1)[0].resolve(msg);
    else queue.push(msg);
  });
  const opened = new Promise((resolve, reject) => {
    ws.once('open', resolve);
    ws.once('error', reject);
  });
  // The next message (queued or arriving) for which pred(json) holds; rejects after timeoutMs.
  function next(pred, what, timeoutMs = 10000) {
    const i = queue.findIndex((m) => pred(m.json));
    if (i >= 0) return Promise.resolve(queue.splice(i, 1)[0]);
    return new Promise((resolve, reject) => {
      const waiter = { pred, resolve: (m) => { clearTimeout(timer); resolve(m); } };
      const timer = setTimeout(() => {
        waiters.splice(waiters.indexOf(waiter), 1);
        reject(new Error(`no ${what} within ${timeoutMs} ms on ${url} (${received.length} messages so far; closed: ${JSON.stringify(closed)})`));
      }, timeoutMs);
      waiters.push(waiter);
    });
  }
  return { ws, opened, closing, next, received, queue };
}
