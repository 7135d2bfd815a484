// A stand-in feed for the browser benchmark: serves web/ and the REST reads the page makes, and
// streams FIX messages in the server's exact JSON (docs/api.md) over a real WebSocket (RFC 6455,
// written out here: server-to-client text frames need no masking). The real server's simulator
// has one tag; this one moves `tags` tags at `hz` fixes per second per source. `quality(k, source)`
// gives each fix of tag k its quality (default 'ok'; the real engine's degraded and reinit fixes
// cannot be provoked on demand, so the dashboard test of their markers feeds them from here), and
// `centre(k)` the [x, y] (m) it circles (default: a 10 x 10 grid over the area), `height(k)` its
// z and `szz(k)` that z's variance (default 0.3 m, 1e-6 m^2: the paper's flat site).
import http from 'node:http';
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { repoRoot } from './server_process.mjs';

const WEB = path.join(repoRoot, 'web');
const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.css': 'text/css; charset=utf-8', '.svg': 'image/svg+xml' };
const WS_GUID = '258EAFA5-E914-47DA-95CA-C5AB0DC85B11';

// The paper's 1.2 m square and its nine reference points.
const ANCHORS = [{ id: 'A0', x: 0, y: 0, z: 0.3 }, { id: 'A1', x: 1.2, y: 0, z: 0.3 }, { id: 'A2', x: 1.2, y: 1.2, z: 0.3 }, { id: 'A3', x: 0, y: 1.2, z: 0.3 }];
const POINTS = [0.3, 0.6, 0.9].flatMap((y, j) => [0.3, 0.6, 0.9].map((x, i) => ({ id: j * 3 + i + 1, name: `P${j * 3 + i + 1}`, x, y, z: 0.3 })));

function textFrame(s) {
  const payload = Buffer.from(s);
  const n = payload.length;
  const head = n < 126 ? Buffer.from([0x81, n]) : n < 65536 ? Buffer.from([0x81, 126, n >> 8, n & 255]) : null;
  if (!head) throw new Error('frame too large');
  return Buffer.concat([head, payload]);
}

const gridCentre = (k) => [0.15 + 0.9 * ((k % 10) / 9), 0.15 + 0.9 * (Math.floor(k / 10) / 9)];

export async function startFeed({ tags = 100, hz = 10, quality = () => 'ok', centre = gridCentre, height = () => 0.3, szz = () => 1e-6 } = {}) {
  const sockets = new Set();
  const rest = {
    '/api/v1/anchors': { anchors: ANCHORS },
    '/api/v1/reference-points': { reference_points: POINTS },
    '/api/v1/tags': { tags: [] },
    '/api/v1/stats': { run: 1, overall: {}, points: [] },
    '/api/v1/runs': { runs: [{ id: 1, name: 'benchmark feed', started_ts: Date.now(), stopped_ts: null, config: {} }] },
    '/api/v1/fixes': { fixes: [], next_cursor: null },
    '/api/v1/antenna-delays': { anchors: {}, tags: {}, precedence: 'none configured' },
    '/api/v1/survey': { state: 'idle', progress: 0, message: null, ranges: 0, pairs: [], anchors_seen: [], result: null, applied: false },
    '/api/v1/anchors/versions': { versions: [], max_versions: 100 },
    '/api/v1/calibration/tag-delay': { state: 'idle', result: null },
    // No ranges behind these fixes: the lists show the feed's tags with dashes for the server's part.
    '/api/v1/tracking': { now_ts: Date.now(), snapshot_ts: null, tags: [], tags_omitted: 0, anchors: [] },
    '/api/v1/zones': { dwell_s: 1, zones: [] },
    '/api/v1/floorplan/placement': { origin: { x: 0, y: 0 }, metres_per_pixel: 0.01, rotation_deg: 0, updated_ts: null, image: null },
  };
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    if (url.pathname === '/api/v1/health') {
      const body = { status: 'ok', version: 'bench-feed', uptime_s: 1, run: { id: 1, name: 'benchmark feed', started_ts: Date.now() },
        sources: [{ name: 'bench-feed', parser: 'json', transport: 'websocket', state: 'running', bytes: 0, messages: sent, bad_frames: 0, ignored: 0 }],
        storage: { path: '-', queue_depth: 0, queue_capacity: 1, written_fixes: 0, written_measurements: 0, state: 'ok' },
        websocket: { clients: sockets.size, dropped: 0 } };
      res.writeHead(200, { 'Content-Type': 'application/json' });
      res.end(JSON.stringify(body));
      return;
    }
    if (rest[url.pathname]) {
      res.writeHead(200, { 'Content-Type': 'application/json' });
      res.end(JSON.stringify(rest[url.pathname]));
      return;
    }
    const rel = url.pathname === '/' ? 'index.html' : url.pathname.slice(1);
    const file = path.join(WEB, path.normalize(rel));
    if (!file.startsWith(WEB) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404, { 'Content-Type': 'application/json' });
      res.end('{"error":{"code":"not_found","message":"no such file"}}');
      return;
    }
    res.writeHead(200, { 'Content-Type': TYPES[path.extname(file)] || 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  server.on('upgrade', (req, socket) => {
    const url = new URL(req.url, 'http://feed');
    if (url.pathname !== '/api/v1/stream') { socket.destroy(); return; }
    // ?batch=1 (docs/api.md): a frame carries the fixes of one timer tick as a JSON array, as the
    // server writes every fix queued for a client in one frame.
    socket.batched = url.searchParams.get('batch') === '1';
    const accept = crypto.createHash('sha1').update(req.headers['sec-websocket-key'] + WS_GUID).digest('base64');
    socket.write(`HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: ${accept}\r\n\r\n`);
    socket.setNoDelay(true);
    sockets.add(socket);
    socket.on('data', () => {}); // client frames (close, pong) are not needed here
    socket.on('close', () => sockets.delete(socket));
    socket.on('error', () => sockets.delete(socket));
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));

  // Every tag circles its own centre; fixes of all tags are spread evenly over each period.
  let id = 0, sent = 0, tick = 0;
  const t0 = Date.now();
  const SLOTS = 10; // timer ticks per fix period
  const timer = setInterval(() => {
    const slot = tick % SLOTS;
    const fixes = [];
    for (let k = slot; k < tags; k += SLOTS) {
      const t = (Date.now() - t0) / 1000;
      const [cx, cy] = centre(k);
      const a = 2 * Math.PI * 0.2 * t + k;
      const x = cx + 0.05 * Math.cos(a), y = cy + 0.05 * Math.sin(a);
      for (const source of ['uwb', 'fused']) {
        const noise = source === 'uwb' ? 0.02 : 0.005;
        const fix = { type: 'fix', id: ++id, run: 1, tag: `T${k}`, source, t, ts: Date.now(),
          x: x + noise * (Math.random() - 0.5), y: y + noise * (Math.random() - 0.5), z: height(k),
          sxx: 4e-4, syy: 2.5e-4, szz: szz(k), sxy: 5e-5, vx: 0, vy: 0, vz: 0, ref_point: null, err: null,
          quality: quality(k, source) };
        fixes.push(fix);
      }
    }
    tick += 1;
    if (fixes.length === 0) return;
    const single = Buffer.concat(fixes.map((f) => textFrame(JSON.stringify(f))));
    const batched = textFrame(JSON.stringify(fixes));
    for (const s of sockets) { s.write(s.batched ? batched : single); sent += fixes.length; }
  }, 1000 / hz / SLOTS);

  return {
    port: server.address().port,
    get sent() { return sent; },
    close: () => new Promise((r) => { clearInterval(timer); for (const s of sockets) s.destroy(); server.close(r); }),
  };
}
