// WebSocket client for /api/v1/stream with automatic reconnect.
//
// States: "connecting" (first attempt or an attempt in flight), "live" (socket open),
// "reconnecting" (waiting for the next attempt; retryAt says when). The delay doubles after each
// failed attempt up to a ceiling, with jitter so many dashboards do not reconnect in lockstep
// after a server restart; it resets once a connection opens.
//
// Messages are handed on as the text that came (onText): decoding is the caller's, which runs
// this class inside a Worker (stream_worker.js) so that 2000 messages a second stay off the page.

const BASE_DELAY_MS = 500;
const MAX_DELAY_MS = 8000;
const JITTER = 0.2;            // +-20 % of the delay
const CONNECT_TIMEOUT_MS = 5000; // an attempt that neither opens nor fails is abandoned

export class FixStream {
  // `url`: a string, or a function called before every attempt (the address carries the tab's
  // token, which may change between attempts).
  constructor(url, { onText, onState, onOpen } = {}) {
    this.url = url;
    this.onText = onText || (() => {});
    this.onState = onState || (() => {});
    this.onOpen = onOpen || (() => {});
    this.ws = null;
    this.failures = 0;
    this.retryTimer = null;
    this.connectTimer = null;
    this.stopped = false;
    this.state = { name: 'connecting', retryAt: null, attempt: 0 };
  }

  start() {
    this.stopped = false;
    this.#connect();
  }

  stop() {
    this.stopped = true;
    clearTimeout(this.retryTimer);
    clearTimeout(this.connectTimer);
    if (this.ws) this.ws.close();
  }

  // Tries at once instead of at the end of the backoff (a token was just given); nothing when
  // the socket is open or an attempt is in flight.
  retryNow() {
    if (this.stopped || this.state.name !== 'reconnecting') return;
    this.#connect();
  }

  #setState(name, retryAt = null) {
    this.state = { name, retryAt, attempt: this.failures };
    this.onState(this.state);
  }

  #connect() {
    clearTimeout(this.retryTimer);
    if (this.state.name !== 'reconnecting') this.#setState('connecting');
    let ws;
    try {
      ws = new WebSocket(typeof this.url === 'function' ? this.url() : this.url);
    } catch {
      this.#scheduleRetry();
      return;
    }
    this.ws = ws;
    this.connectTimer = setTimeout(() => {
      if (ws.readyState === WebSocket.CONNECTING) ws.close();
    }, CONNECT_TIMEOUT_MS);

    ws.onopen = () => {
      clearTimeout(this.connectTimer);
      this.failures = 0;
      this.#setState('live');
      this.onOpen();
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data !== 'string') return; // the API sends text frames only
      this.onText(ev.data);
    };
    // "error" is always followed by "close"; handle the retry there only.
    ws.onerror = () => {};
    ws.onclose = () => {
      clearTimeout(this.connectTimer);
      if (this.ws === ws) this.ws = null;
      if (!this.stopped) this.#scheduleRetry();
    };
  }

  #scheduleRetry() {
    const exp = Math.min(MAX_DELAY_MS, BASE_DELAY_MS * 2 ** this.failures);
    const delay = exp * (1 + JITTER * (2 * Math.random() - 1));
    this.failures += 1;
    this.#setState('reconnecting', Date.now() + delay);
    this.retryTimer = setTimeout(() => this.#connect(), delay);
  }
}
