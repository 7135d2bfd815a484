// The header's one word for the page's data: it must say what the server says. The stream being
// open is not "live": a finished simulation (the run's stopped_ts in /api/v1/health) or a source
// that went quiet leaves the stream open with nothing on it.
//
//   connecting / reconnecting   the stream is not open (the stream client's own states)
//   finished                    the run fixes go to was stopped and no fresh fix arrives
//   idle                        the run goes on but no fix is fresher than staleAfterS
//   live                        fixes fresher than staleAfterS arrive

import { seconds } from './format.js';

// conn: {name, retryAt}; run: health's run (or null); newestAgeS: the age of the newest fix held
// (server clock, s) or null; now: the page's clock (ms), for the reconnect countdown.
export function liveState({ conn, run, newestAgeS, staleAfterS, now = Date.now() }) {
  if (conn.name === 'connecting') return { name: 'connecting', text: 'connecting\u2026' };
  if (conn.name === 'reconnecting') {
    const s = Math.ceil((conn.retryAt - now) / 1000);
    return { name: 'reconnecting', text: s > 0 ? `reconnecting in ${s} s` : 'reconnecting\u2026' };
  }
  if (conn.name !== 'live') return { name: conn.name, text: conn.name };
  const fresh = Number.isFinite(newestAgeS) && newestAgeS <= staleAfterS;
  const stopped = Boolean(run && Number.isFinite(run.stopped_ts));
  if (fresh) return { name: 'live', text: stopped ? 'live (run stopped)' : 'live' };
  const quiet = Number.isFinite(newestAgeS) ? `last fix ${seconds(newestAgeS)} ago` : 'no fixes yet';
  if (stopped) return { name: 'finished', text: `run finished \u00b7 ${quiet}` };
  return { name: 'idle', text: Number.isFinite(newestAgeS) ? `no fixes \u00b7 ${quiet}` : 'waiting for fixes' };
}
