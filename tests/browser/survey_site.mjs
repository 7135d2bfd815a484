// A live site for the survey tests: a ceiling-cart recording from `uwbfuse simulate` (five
// anchors that range each other, one tag) without its anchor lines, replayed as the server's
// file source, and a configuration whose anchors are a few cm off the recording's true ones.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { repoRoot } from './server_process.mjs';

export const DISPLACED = { A0: [0.03, -0.03], A1: [-0.04, 0.03], A2: [0.04, -0.04], A3: [-0.04, 0.04], A4: [0.04, -0.04] }; // m

// The recording without its anchor lines, the true anchors, and a configuration with them displaced.
export function surveySite(bin, tmp) {
  const full = path.join(tmp, 'full.jsonl');
  execFileSync(bin, ['simulate', '--scenario', 'ceiling-cart', '--seed', '3', '--duration', '200', '--imu', 'off', '--out', full],
    { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] });
  const truth = {};
  const lines = [];
  for (const line of fs.readFileSync(full, 'utf8').split('\n')) {
    if (!line) continue;
    const m = JSON.parse(line);
    if (m.type === 'anchor') truth[m.id] = [m.x, m.y, m.z];
    else lines.push(line);
  }
  const rec = path.join(tmp, 'cart.jsonl');
  fs.writeFileSync(rec, lines.join('\n') + '\n');
  const configured = Object.entries(truth).map(([id, [x, y, z]]) => ({ id, x: x + DISPLACED[id][0], y: y + DISPLACED[id][1], z }));
  const config = path.join(tmp, 'site.json');
  fs.writeFileSync(config, JSON.stringify({
    anchors: configured, tags: [{ id: 'T0' }],
    sources: [{ name: 'rec', parser: 'jsonl', transport: `file:${rec}?pace=device&speed=4` }],
  }));
  return { truth, configured, config };
}

