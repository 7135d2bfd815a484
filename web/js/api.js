// REST client for /api/v1 (docs/api.md). Same origin as the page; every request has a timeout
// so a hung server shows up as an error rather than a stuck dashboard.

export class ApiError extends Error {
  constructor(message, { status = 0, code = 'network' } = {}) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
  }
}

const DEFAULT_TIMEOUT_MS = 3000;

// ---- the tab's access token (docs/security.md, docs/dashboard.md) ----------------------------
// One token per tab, of role read or admin: taken from `?token=` in the page address (and then
// removed from the address, so it is not bookmarked, shared or kept in the history) or typed into
// the Administration panel. Kept in sessionStorage: this tab only, gone when it closes. REST calls
// send it as `Authorization: Bearer`; the stream as `?token=`, since a browser cannot set headers
// on a WebSocket (the server keeps queries out of its logs).
export const TOKEN_KEY = 'uwbfuse.token';

export function storedToken() {
  try {
    return globalThis.sessionStorage ? sessionStorage.getItem(TOKEN_KEY) : null;
  } catch {
    return null; // storage disabled by the browser: no token
  }
}

export function setToken(token) {
  const t = (token || '').trim();
  if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
}

// `?token=T` in the page address: stores T and takes it out of the address. True if there was one.
export function adoptTokenFromUrl(loc = window.location, hist = window.history) {
  const url = new URL(loc.href);
  if (!url.searchParams.has('token')) return false;
  setToken(url.searchParams.get('token'));
  url.searchParams.delete('token');
  hist.replaceState(hist.state, '', `${url.pathname}${url.search}${url.hash}`);
  return true;
}

// What to tell the user when the server refused a read (HTTP 401) for want of a valid token.
// `page` is the dashboard's address without a query, e.g. "http://host:8080/".
export function tokenAdvice(hasToken, page) {
  const how = `open the dashboard as ${page}?token=TOKEN or enter the token under Administration ` +
    '(create one with: uwbfuse token create --role read --db DB)';
  return hasToken
    ? `The server refused this tab's token (HTTP 401): it is unknown or revoked. Use another one: ${how}.`
    : `This server needs a read token to show data (it runs with --require-read-token): ${how}.`;
}

export async function getJson(path, opts = {}) {
  return requestJson('GET', path, opts);
}

// One JSON request. `token` (default: the tab's) goes in the Authorization header (never in the
// URL, which ends up in logs and the history); `body` is sent as JSON, or `blob` as it is (a
// floor plan image, Content-Type its type). A 204 answers null.
export async function requestJson(method, path, { timeoutMs = DEFAULT_TIMEOUT_MS, token = storedToken(), body, blob } = {}) {
  const ctrl = new AbortController();
  const timer = setTimeout(() => ctrl.abort(), timeoutMs);
  let res;
  const headers = authHeaders(token, { Accept: 'application/json' });
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  if (blob !== undefined) headers['Content-Type'] = blob.type;
  try {
    res = await fetch(path, { method, signal: ctrl.signal, headers, cache: 'no-store',
      body: blob !== undefined ? blob : body === undefined ? undefined : JSON.stringify(body) });
  } catch (e) {
    const timedOut = e && e.name === 'AbortError';
    throw new ApiError(timedOut ? `${path}: no answer within ${timeoutMs} ms` : `${path}: server unreachable`,
      { code: timedOut ? 'timeout' : 'network' });
  } finally {
    clearTimeout(timer);
  }
  if (res.status === 204) return null;
  let answer = null;
  try {
    answer = await res.json();
  } catch {
    throw new ApiError(`${path}: HTTP ${res.status}, response is not JSON`, { status: res.status, code: 'bad_response' });
  }
  if (!res.ok) throw answerError(path, res.status, answer);
  return answer;
}

// The tab's token goes in the Authorization header, never in the URL (which ends up in logs).
function authHeaders(token, headers = {}) {
  return token ? { ...headers, Authorization: `Bearer ${token}` } : headers;
}

// An answer that is not 2xx, as an ApiError carrying the server's own message and code.
function answerError(path, status, answer) {
  const err = answer && answer.error;
  return new ApiError(`${path}: ${err && err.message ? err.message : `HTTP ${status}`}`,
    { status, code: (err && err.code) || 'http_error' });
}

// A GET whose body the caller reads itself (the CSV export, streamed; the floor plan image, with
// `cache: 'no-cache'` so the browser revalidates its copy by ETag): the Response when it is 2xx,
// else an ApiError as requestJson throws.
export async function fetchOk(path, { token = storedToken(), cache = 'no-store' } = {}) {
  let res;
  try {
    res = await fetch(path, { headers: authHeaders(token), cache });
  } catch {
    throw new ApiError(`${path}: server unreachable`, { code: 'network' });
  }
  if (res.ok) return res;
  let answer = null;
  try { answer = await res.json(); } catch { /* not the API's JSON error */ }
  throw answerError(path, res.status, answer);
}

// Query string of the defined, non-empty parameters.
export function query(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== null && v !== '') q.set(k, String(v));
  const s = q.toString();
  return s ? `?${s}` : '';
}

// Every stored fix matching `filter` ({run, tag, source, from, to}), oldest first, following the
// keyset cursor page by page. Stops at `max` fixes (the caller says so to the user) or when
// `signal().cancelled`; onProgress(n) after each page.
export async function fetchAllFixes(filter, { max = 200000, pageSize = 10000, onProgress = () => {}, cancelled = () => false } = {}) {
  const fixes = [];
  let cursor = null;
  for (;;) {
    const page = await getJson(`/api/v1/fixes${query({ ...filter, limit: Math.min(pageSize, max - fixes.length), cursor })}`,
      { timeoutMs: 15000 });
    if (cancelled()) return { fixes, truncated: false, cancelled: true };
    for (const f of page.fixes || []) fixes.push(f);
    onProgress(fixes.length);
    cursor = page.next_cursor;
    if (!cursor) return { fixes, truncated: false };
    if (fixes.length >= max) return { fixes, truncated: true };
  }
}

export const fixesCsvUrl = (filter) => `/api/v1/fixes.csv${query(filter)}`;
export const zoneEventsCsvUrl = (filter) => `/api/v1/zone-events.csv${query(filter)}`;

export const api = {
  health: () => getJson('/api/v1/health'),
  anchors: () => getJson('/api/v1/anchors').then((b) => (Array.isArray(b.anchors) ? b.anchors : [])),
  referencePoints: () => getJson('/api/v1/reference-points')
    .then((b) => (Array.isArray(b.reference_points) ? b.reference_points : [])),
  tags: () => getJson('/api/v1/tags').then((b) => (Array.isArray(b.tags) ? b.tags : [])),
  // The statistics of `run` (health's current run), or of the server's current run without one.
  stats: (run) => getJson(run === null || run === undefined ? '/api/v1/stats' : `/api/v1/stats?run=${encodeURIComponent(run)}`),
  tracking: () => getJson('/api/v1/tracking'),
  survey: () => getJson('/api/v1/survey'),
  runs: () => getJson('/api/v1/runs').then((b) => (Array.isArray(b.runs) ? b.runs : [])),
  floorplanPlacement: () => getJson('/api/v1/floorplan/placement'),
};

// The batched stream (`?batch=1`: a frame carries every fix queued for this client, as a JSON
// array): at 100 tags the browser's cost of delivering a WebSocket message, not the decoding, is
// what a frame per fix spends.
export function streamUrl(loc = window.location, token = storedToken()) {
  const scheme = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${loc.host}/api/v1/stream?batch=1${token ? `&token=${encodeURIComponent(token)}` : ''}`;
}
