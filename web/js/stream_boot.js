// A classic script run as soon as it arrives (index.html, `async`), before the page's module graph
// has loaded: it creates the stream's module worker, whose start-up (a thread, its own module
// loads) took about a second on the busy 2-core test machine and used to begin only after every
// module of main.js had run. stream_client.js adopts this worker and sends it the stream's
// address; where it could not be made, stream_client.js makes its own or falls back.
try {
  self.uwbfuseEarlyWorker = new Worker('js/stream_worker.js', { type: 'module' });
} catch {
  self.uwbfuseEarlyWorker = null;
}
