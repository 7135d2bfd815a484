// The tag and anchor lists' rows, without the DOM (node unit tests in web_modules.test.mjs):
// what each column shows, the search and filters over tags, and the anchors' range rate from two
// /api/v1/tracking snapshots.
//
// Tags come from the page's live state (last seen, rate, quality, source, speed: the stream) and
// from /api/v1/tracking (range offset, rejected share), its zones from the page's zone occupancy
// (zone_state.js); anchors from /api/v1/anchors (configured
// position), /api/v1/tracking (ranges, rejected, last seen) and /api/v1/survey (surveyed position).

import { isNum } from './format.js';

export const QUALITY_FILTERS = ['all', 'ok', 'degraded', 'reinit', 'stale'];
export const SOURCE_FILTERS = ['all', 'fused', 'uwb'];

// fix_state tags map -> one row per tag.
//   ageOf(track): s since the track's last fix was made (the page's one clock)
//   rateOf(tag): fixes/s of the tag (both sources)
//   tracking: the last /api/v1/tracking body or null
//   zonesOf(tag): [{id, name}] of the zones the tag is in now
export function tagRows(tags, { ageOf, rateOf, tracking, staleAfterS, zonesOf = () => [] }) {
  const byTag = new Map(((tracking && tracking.tags) || []).map((t) => [t.tag, t]));
  const rows = [];
  for (const [tag, entry] of tags) {
    const tracks = [entry.fused, entry.uwb].filter(Boolean);
    if (!tracks.length) continue;
    const ages = tracks.map(ageOf);
    const ageS = Math.min(...ages);
    const newest = tracks[ages.indexOf(ageS)];
    // The fused fix is the tag's position; the UWB-only one stands in when there is no fused one.
    const main = entry.fused || entry.uwb;
    const f = main.last;
    const t = byTag.get(tag);
    const speed = isNum(f.vx) && isNum(f.vy) && entry.fused ? Math.hypot(f.vx, f.vy) : null;
    rows.push({
      tag,
      ageS,
      stale: ageS > staleAfterS,
      rate: rateOf(tag),
      quality: f.quality,
      // What the position comes from: the fused filter (with the IMU, or the range-only track
      // while the IMU filter is not trusted) or the UWB-only multilateration.
      source: entry.fused ? 'fused' : 'uwb',
      sourceText: entry.fused ? (t ? (t.imu_output ? 'EKF fused (UWB + IMU)' : 'EKF fused (ranges only)') : 'EKF fused') : 'UWB-only',
      newestSource: newest === entry.fused ? 'fused' : 'uwb',
      speed,
      offsetM: t && isNum(t.range_offset_m) ? t.range_offset_m : null,
      offsetSigmaM: t && isNum(t.range_offset_sigma_m) ? t.range_offset_sigma_m : null,
      rejectedShare: t && isNum(t.rejected_share) ? t.rejected_share : null,
      zones: zonesOf(tag).map((z) => z.name || z.id),
    });
  }
  rows.sort((a, b) => a.tag.localeCompare(b.tag, 'en', { numeric: true }));
  return rows;
}

// search: a substring of the tag id, case-insensitive; quality: QUALITY_FILTERS ('stale': tags
// with no fresh fix, whatever their quality; any other value: fresh tags of that quality);
// source: SOURCE_FILTERS.
export function filterTagRows(rows, { search = '', quality = 'all', source = 'all' } = {}) {
  const needle = search.trim().toLowerCase();
  return rows.filter((r) => {
    if (needle && !r.tag.toLowerCase().includes(needle)) return false;
    if (quality === 'stale' && !r.stale) return false;
    if (quality !== 'all' && quality !== 'stale' && (r.stale || r.quality !== quality)) return false;
    if (source !== 'all' && r.source !== source) return false;
    return true;
  });
}

// Ranges per second of each anchor between two tracking bodies (by their snapshot_ts); null when
// there is no earlier one or no time passed between them.
export function rangeRates(previous, current) {
  const out = new Map();
  if (!current) return out;
  const dtS = previous && isNum(previous.snapshot_ts) && isNum(current.snapshot_ts)
    ? (current.snapshot_ts - previous.snapshot_ts) / 1000 : 0;
  const before = new Map(((previous && previous.anchors) || []).map((a) => [a.id, a]));
  for (const a of current.anchors || []) {
    const b = before.get(a.id);
    out.set(a.id, dtS > 0 && b && a.ranges >= b.ranges ? (a.ranges - b.ranges) / dtS : null);
  }
  return out;
}

// A snapshot older than this (against the answer's now_ts) means the run's thread has stopped
// copying: nothing arrives (a finished simulation; a live run copies every 100 ms even when idle).
export const STILL_SNAPSHOT_MS = 1000;

// The anchors' rates after a new tracking body: from the change since the last one; the same
// snapshot again keeps the last rates while it is recent, and reads 0 once it is STILL_SNAPSHOT_MS
// old. Returns {rates, tracking} to keep for the next body.
export function nextRates(last, body, rates) {
  if (!body) return { rates, tracking: last };
  if (last && body.snapshot_ts === last.snapshot_ts) {
    const still = isNum(body.now_ts) && isNum(body.snapshot_ts) && body.now_ts - body.snapshot_ts > STILL_SNAPSHOT_MS;
    return { rates: still ? new Map((body.anchors || []).map((a) => [a.id, 0])) : rates, tracking: body };
  }
  return { rates: rangeRates(last, body), tracking: body };
}

// One row per configured anchor, then any anchor that ranged but is no longer configured.
//   anchors: /api/v1/anchors ([{id,x,y,z}]); tracking: the last /api/v1/tracking body;
//   rates: rangeRates(); survey: the last /api/v1/survey body (its result's anchors, if any);
//   ageOfTs(ts): s since the server-clock epoch ms ts.
export function anchorRows(anchors, { tracking, rates, survey, ageOfTs }) {
  const tracked = new Map(((tracking && tracking.anchors) || []).map((a) => [a.id, a]));
  const surveyed = new Map(((survey && survey.result && survey.result.anchors) || []).map((a) => [a.id, a]));
  const row = (id, configured) => {
    const t = tracked.get(id);
    const s = surveyed.get(id);
    return {
      id,
      configured: configured || null,
      ranges: t ? t.ranges : null,
      rate: rates.has(id) ? rates.get(id) : null,
      rejectedShare: t && isNum(t.rejected_share) ? t.rejected_share : null,
      lastSeenS: t && isNum(t.last_ts) ? ageOfTs(t.last_ts) : null,
      surveyed: s ? { x: s.x, y: s.y, z: s.z } : null,
      // surveyed minus configured, m (the survey's own difference, against the layout it saw)
      differenceM: s && s.difference_m && isNum(s.difference_m.total) ? s.difference_m.total : null,
      inSet: Boolean(configured),
    };
  };
  const rows = (anchors || []).map((a) => row(a.id, { x: a.x, y: a.y, z: a.z }));
  const listed = new Set(rows.map((r) => r.id));
  for (const id of tracked.keys()) if (!listed.has(id)) rows.push(row(id, null));
  return rows;
}
