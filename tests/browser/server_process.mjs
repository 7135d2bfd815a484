// Starts and stops the real `uwbfuse serve` binary for the browser test.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import readline from 'node:readline';
import { fileURLToPath } from 'node:url';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');

export function serverBinary() {
  const bin = path.resolve(repoRoot, process.env.UWBFUSE_BIN || 'build/server/cli/uwbfuse');
  if (!fs.existsSync(bin)) {
    throw new Error(`server binary not found: ${bin}. Build it (cmake --build build --target uwbfuse) ` +
      'or point UWBFUSE_BIN at it.');
  }
  return bin;
}

const TAIL_LINES = 40; // of the server's output kept for failure messages

// Runs `bin serve --listen 127.0.0.1:<port> --db <db> --sim paper --speed <speed> --web web <extraArgs>`
// from the repo root and resolves once it prints its listening line. `sim: false` leaves out the
// simulator's options (for `extraArgs: ['--config', FILE]`). `web`: another dashboard to serve (an
// older checkout's, to show a browser test fails without a fix).
export function startServer({ bin, db, port = 0, speed = 20, timeoutMs = 15000, extraArgs = [], sim = true, web = path.join(repoRoot, 'web') }) {
  // --web: this checkout's dashboard, also when UWBFUSE_BIN is a binary built elsewhere (whose
  // default web root is next to its own source tree).
  const args = ['serve', '--listen', `127.0.0.1:${port}`, '--db', db, ...(sim ? ['--sim', 'paper', '--speed', String(speed)] : []),
    '--web', web, ...extraArgs];
  const proc = spawn(bin, args, { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] });
  const tail = [];
  const keep = (prefix) => (line) => {
    tail.push(`${prefix}${line}`);
    if (tail.length > TAIL_LINES) tail.shift();
  };
  const exited = new Promise((resolve) => proc.once('exit', (code, signal) => resolve({ code, signal })));
  // Both pipes are drained for the whole life of the process so it can never block on a full pipe.
  readline.createInterface({ input: proc.stderr }).on('line', keep('stderr: '));
  const out = readline.createInterface({ input: proc.stdout });
  out.on('line', keep('stdout: '));

  const ready = new Promise((resolve, reject) => {
    const timer = setTimeout(() => {
      reject(new Error(`server did not print "listening on http://127.0.0.1:PORT" within ${timeoutMs} ms\n${tail.join('\n')}`));
    }, timeoutMs);
    out.on('line', (line) => {
      const m = /listening on http:\/\/127\.0\.0\.1:(\d+)/.exec(line);
      if (m) { clearTimeout(timer); resolve(Number(m[1])); }
    });
    proc.once('error', (e) => { clearTimeout(timer); reject(e); });
    exited.then(({ code, signal }) => {
      clearTimeout(timer);
      reject(new Error(`server exited (code ${code}, signal ${signal}) before listening\n${tail.join('\n')}`));
    });
  });
  return ready.then((actualPort) => ({ proc, port: actualPort, exited, tail }));
}

// Sends `signal` and waits for the exit; SIGKILLs after timeoutMs and reports that it had to.
export async function stopServer(server, signal = 'SIGTERM', timeoutMs = 10000) {
  if (server.proc.exitCode !== null || server.proc.signalCode !== null) return server.exited;
  server.proc.kill(signal);
  let timer;
  const timeout = new Promise((resolve) => {
    timer = setTimeout(() => { server.proc.kill('SIGKILL'); resolve({ timedOut: true }); }, timeoutMs);
  });
  const result = await Promise.race([server.exited, timeout]);
  clearTimeout(timer);
  if (result.timedOut) return { ...(await server.exited), timedOut: true };
  return result;
}
