// The "System" panel: the server's own account of its sources, storage and stream
// (/api/v1/health), shown as a definition list.

import { count, seconds, metres, DASH } from './format.js';
import { localStamp } from './time_zone.js';

// Health is asked every 5 s while live; an answer older than this is out of date.
export const HEALTH_OUT_OF_DATE_S = 12;

function item(dl, label, value, attrs = {}) {
  const dt = document.createElement('dt');
  dt.textContent = label;
  const dd = document.createElement('dd');
  dd.textContent = value;
  for (const [k, v] of Object.entries(attrs)) dd.setAttribute(k, v);
  dl.append(dt, dd);
}

export function renderHealth(dl, h) {
  dl.replaceChildren();
  if (!h) { item(dl, 'server', DASH); return; }
  // The server's own verdict first: `degraded` says why and what to do (docs/api.md).
  const reasons = Array.isArray(h.reasons) ? h.reasons : [];
  item(dl, 'status', reasons.length ? `${h.status} \u00b7 ${reasons.join(' \u00b7 ')}` : (h.status ?? DASH),
    { 'data-state': h.status === 'ok' ? 'ok' : 'error' });
  item(dl, 'version', h.version ?? DASH);
  item(dl, 'uptime', seconds(h.uptime_s));
  for (const s of Array.isArray(h.sources) ? h.sources.slice(0, 16) : []) {
    const bad = (s.bad_frames ?? 0) + (s.ignored ?? 0);
    item(dl, `source ${s.name ?? '?'}`,
      `${s.state ?? DASH} \u00b7 ${count(s.messages)} msgs \u00b7 ${count(bad)} bad/ignored`,
      { 'data-state': String(s.state ?? '') });
  }
  if (h.storage) {
    const st = h.storage;
    item(dl, 'storage', `${st.state ?? DASH} \u00b7 queue ${count(st.queue_depth)} of ${count(st.queue_capacity)} \u00b7 ${count(st.written_fixes)} fixes stored`,
      { 'data-state': String(st.state ?? '') });
  }
  const am = h.anchor_monitor;
  if (am) {
    const text = am.state === 'alarm' && am.moved_anchor
      ? `alarm · ${am.moved_anchor.id} moved ${metres(am.moved_anchor.distance_m, 2)}`
      : am.state === 'no_data'
        ? 'no anchor-to-anchor ranges'
        : `${am.state ?? DASH} · ${count(am.judged_pairs)} pairs · common bias ${metres(am.common_bias_m, 3)}`;
    item(dl, 'anchors', text, { 'data-state': am.state === 'alarm' ? 'error' : String(am.state ?? '') });
  }
  if (h.websocket) item(dl, 'stream', `${count(h.websocket.clients)} clients \u00b7 ${count(h.websocket.dropped)} dropped msgs`);
}

// The banner over the page while the moved-anchor monitor is alarmed (/api/v1/health
// anchor_monitor.alarm: which anchor, by how much, which pairs, and to re-survey); '' otherwise.
export function anchorAlarmText(h) {
  const am = h && h.anchor_monitor;
  if (!am || am.state !== 'alarm' || typeof am.alarm !== 'string') return '';
  return `Moved anchor: ${am.alarm}`;
}

// '' while the System panel's values are current; else why they are not and how old they are. The
// panel keeps the last answer (more use than a blank while the server restarts) but must not
// pass it off as the present. lastOkAt: page clock (ms) of the last answer, or null; live: the
// stream is open (health is only asked then).
export function healthAgeText({ lastOkAt, now, live, error = '' }) {
  if (lastOkAt === null || lastOkAt === undefined) return live ? '' : 'no answer from the server yet';
  const age = (now - lastOkAt) / 1000;
  if (live && age <= HEALTH_OUT_OF_DATE_S && !error) return '';
  const why = !live ? 'the server is unreachable' : error ? `the server did not answer (${error})` : 'no recent answer';
  return `out of date: ${why}; these are the values of ${seconds(age)} ago (${localStamp(lastOkAt)})`;
}
