// CPU time per thread of the running Chromium processes, from Linux's /proc (utime + stime of
// each thread; no tracing, so it costs the browser nothing). Used by bench_dashboard.mjs --cpu to
// say where the browser's CPU goes: the page's main thread, the stream worker, the compositor...
import fs from 'node:fs';

const TICKS_PER_S = 100; // USER_HZ on Linux

const parentOf = (pid) => {
  try { const st = fs.readFileSync(`/proc/${pid}/stat`, 'utf8'); return st.slice(st.lastIndexOf(')') + 2).split(' ')[1]; } catch { return null; }
};

// Map "pid/tid" -> { key: "<process type>:<thread name>", ticks } for the Chromium processes
// descending from rootPid (the benchmark's own node process: other browsers are not counted).
export function chromiumThreads(rootPid) {
  const out = new Map();
  let pids = [];
  try { pids = fs.readdirSync('/proc').filter((d) => /^\d+$/.test(d)); } catch { return out; }
  const mine = (pid) => {
    for (let p = pid, n = 0; p && p !== '0' && n < 8; p = parentOf(p), n++) if (p === String(rootPid)) return true;
    return false;
  };
  for (const pid of pids) {
    if (!mine(pid)) continue;
    let cmd;
    try { cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8'); } catch { continue; }
    if (!/chrom(e|ium)/.test(cmd.split('\0')[0])) continue;
    const type = (/--type=([a-z-]+)/.exec(cmd) || [null, 'browser'])[1];
    let tids = [];
    try { tids = fs.readdirSync(`/proc/${pid}/task`); } catch { continue; }
    for (const tid of tids) {
      try {
        const st = fs.readFileSync(`/proc/${pid}/task/${tid}/stat`, 'utf8');
        const name = st.slice(st.indexOf('(') + 1, st.lastIndexOf(')'));
        const f = st.slice(st.lastIndexOf(')') + 2).split(' ');
        out.set(`${pid}/${tid}`, { key: `${type}:${name}`, ticks: Number(f[11]) + Number(f[12]) });
      } catch { /* the thread ended */ }
    }
  }
  return out;
}

// CPU ms per second of wall time by "<process type>:<thread name>" between two snapshots, largest first.
export function cpuBetween(a, b, seconds, top = 8) {
  const agg = new Map();
  for (const [k, v] of b) {
    const d = v.ticks - (a.get(k)?.ticks ?? v.ticks);
    if (d > 0) agg.set(v.key, (agg.get(v.key) || 0) + d);
  }
  const ms = (ticks) => Math.round((1000 * ticks) / TICKS_PER_S / seconds);
  const total = [...agg.values()].reduce((x, y) => x + y, 0);
  return { total_ms_per_s: ms(total),
    threads_ms_per_s: Object.fromEntries([...agg].sort((x, y) => y[1] - x[1]).slice(0, top).map(([k, v]) => [k, ms(v)])) };
}
