// Makes docs/img/dashboard-1366.png and docs/img/dashboard-phone.png (docs/dashboard.md): the real
// serve with the simulator, a floor plan and two zones stored over the REST API as an admin would,
// the dashboard in headless Chromium at 1366 x 900 and at a phone's 390 x 844.
//   UWBFUSE_BIN=build/server/cli/uwbfuse node tools/doc-screenshots.mjs
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from '../tests/browser/node_modules/playwright-core/index.mjs';
import { CHROMIUM_ARGS, sleep } from '../tests/browser/browser_env.mjs';
import { repoRoot, serverBinary, startServer, stopServer } from '../tests/browser/server_process.mjs';

// A floor plan of the room around the paper's 1.2 m table: walls, a door, the table, 50 px per metre.
const FLOOR_SVG = `<svg xmlns="http://www.w3.org/2000/svg" width="150" height="150" viewBox="0 0 150 150">
  <rect width="150" height="150" fill="#f4f1ea"/>
  <path d="M5 5 H145 V145 H90 M60 145 H5 Z" fill="none" stroke="#555" stroke-width="4"/>
  <rect x="25" y="65" width="60" height="60" fill="#e2d6c2" stroke="#8a7a60" stroke-width="1.5"/>
  <rect x="110" y="20" width="30" height="40" fill="#d8e3ea" stroke="#6d8796" stroke-width="1.5"/>
  <text x="113" y="44" font-size="9" fill="#4a5d68">rack</text>
</svg>`;

async function main() {
  const bin = serverBinary();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'uwbfuse-shots-'));
  const db = path.join(tmp, 'shots.db');
  const server = await startServer({ bin, db, speed: 2 });
  const base = `http://127.0.0.1:${server.port}/`;
  const admin = execFileSync(bin, ['token', 'create', '--role', 'admin', '--db', db], { cwd: repoRoot }).toString().trim().split(/\s+/).pop();
  const put = async (route, body, type) => {
    const r = await fetch(base + route, { method: 'PUT', headers: { authorization: `Bearer ${admin}`, 'content-type': type }, body });
    if (!r.ok) throw new Error(`PUT ${route}: ${r.status} ${await r.text()}`);
  };
  // The image's corner at (-0.5, 1.5) m (the image's y grows downwards), 2 cm per pixel.
  await put('api/v1/floorplan', FLOOR_SVG, 'image/svg+xml');
  await put('api/v1/floorplan/placement', JSON.stringify({ origin: { x: -0.5, y: 2.5 }, metres_per_pixel: 0.02, rotation_deg: 0 }), 'application/json');
  await put('api/v1/zones', JSON.stringify({ dwell_s: 1, zones: [
    { id: 'table', name: 'Table', polygon: [[0, 0], [1.2, 0], [1.2, 1.2], [0, 1.2]], z_min: null, z_max: null },
    { id: 'rack', name: 'Rack', polygon: [[1.6, 1.3], [2.3, 1.3], [2.3, 2.2], [1.6, 2.2]], z_min: null, z_max: null },
  ] }), 'application/json');
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: CHROMIUM_ARGS });
  fs.mkdirSync(path.join(repoRoot, 'docs', 'img'), { recursive: true });
  try {
    for (const [name, viewport] of [['dashboard-1366.png', { width: 1366, height: 900 }], ['dashboard-phone.png', { width: 390, height: 844 }]]) {
      const page = await browser.newPage({ viewport, deviceScaleFactor: 1 });
      await page.goto(base);
      await sleep(8000);  // trails and zone occupants fill in
      const out = path.join(repoRoot, 'docs', 'img', name);
      await page.screenshot({ path: out });
      console.log(`wrote ${path.relative(repoRoot, out)}`);
      await page.close();
    }
  } finally {
    await browser.close();
    await stopServer(server);
    fs.rmSync(tmp, { recursive: true, force: true });
  }
}

main().catch((e) => { console.error(e); process.exit(1); });
