// The dashboard's live state: the latest fix per tag and source, and a short trail of each.
//
// Bounds (no unbounded buffer): at most MAX_TAGS tags (fixes of further tags are counted and
// dropped), and each trail keeps only the fixes of the last trailWindowS seconds of the run's
// clock (TRAIL_WINDOW_S unless set), capped at TRAIL_MAX_POINTS (oldest dropped first).
//
// The plan view draws trails incrementally (trail_layer.js): every point added to a trail is also
// logged in trailLog with the point before it, and every change that is not an append (a trail
// cut short or started over, the state cleared) bumps trailEpoch, so cached drawings start over.
// The log is bounded too (TRAIL_LOG_MAX): a full log is dropped and counts as an epoch change.

export const SOURCES = ['uwb', 'fused'];
// How far the estimator trusts a fix (docs/api.md, FIX `quality`): ok; degraded (covariance over
// the bound, or degenerate anchor geometry); reinit (the filter was just (re-)initialised).
export const QUALITIES = ['ok', 'degraded', 'reinit'];
export const TRAIL_WINDOW_S = 5;
const TRAIL_MAX_POINTS = 2000;
export const MAX_TAGS = 256; // the browser benchmark renders 100 tags
export const TRAIL_LOG_MAX = 8192; // appends held for the plan view between two of its frames

function num(v) {
  return typeof v === 'number' && Number.isFinite(v) ? v : null;
}

// A validated, trimmed copy of a FIX object, or null if it is not one.
export function parseFix(m) {
  if (!m || typeof m !== 'object') return null;
  if (typeof m.tag !== 'string' || m.tag === '' || !SOURCES.includes(m.source)) return null;
  const x = num(m.x), y = num(m.y), t = num(m.t);
  if (x === null || y === null || t === null) return null;
  // A server older than the field sends none: its engine had no other quality than ok.
  const quality = m.quality === undefined ? 'ok' : m.quality;
  if (!QUALITIES.includes(quality)) return null;
  return {
    tag: m.tag, source: m.source, run: num(m.run) ?? 0, t, ts: num(m.ts), x, y, z: num(m.z),
    sxx: num(m.sxx), syy: num(m.syy), szz: num(m.szz), sxy: num(m.sxy), vx: num(m.vx), vy: num(m.vy), id: num(m.id),
    refPoint: num(m.ref_point), err: num(m.err), quality,
  };
}

export class FixState {
  constructor({ trailWindowS = TRAIL_WINDOW_S } = {}) {
    this.trailWindowS = trailWindowS; // trails keep this many seconds of the run's clock
    this.tags = new Map(); // tag -> { uwb: Track|undefined, fused: Track|undefined }
    this.generation = 0;   // bumped on every (re)connect; see accept()
    this.version = 0;      // bumped on every visible change, so views know when to redraw
    this.fixesReceived = 0;
    this.rejected = 0;     // malformed messages
    this.droppedTags = 0;  // fixes of tags beyond MAX_TAGS
    this.trailLog = [];    // {source, a: point before or null, b: new point}, drained by the plan view
    this.trailEpoch = 0;
    this.lastT = null;     // run clock of the last fix taken (the trails' "now")
  }

  // The appends since the last call (the caller draws them), oldest first.
  drainTrailLog() {
    const log = this.trailLog;
    this.trailLog = [];
    return log;
  }

  #trailsChanged() {
    this.trailLog = [];
    this.trailEpoch += 1;
  }

  // Forget every tag (history playback rebuilds its state when it seeks backwards).
  clear() {
    this.tags.clear();
    this.lastT = null;
    this.#trailsChanged();
    this.version += 1;
  }

  // Shortens or lengthens the trails; existing trails are cut to the new window at once.
  setTrailWindow(seconds) {
    this.trailWindowS = seconds;
    for (const entry of this.tags.values()) {
      for (const s of SOURCES) {
        const tr = entry[s];
        if (!tr) continue;
        const tEnd = tr.last.t;
        let drop = 0;
        while (drop < tr.trail.length - 1 && tEnd - tr.trail[drop].t > seconds) drop += 1;
        if (drop > 0) tr.trail.splice(0, drop);
      }
    }
    this.#trailsChanged();
    this.version += 1;
  }

  newConnection() {
    this.generation += 1;
  }

  // Takes a fix if it is newer than what we hold. A fix held from an earlier connection always
  // yields (the server may have restarted with a new run, or a new database whose run ids and
  // clock start over); within one connection only same-or-later fixes are taken, so a REST
  // resync that answers after newer stream messages does not move a tag backwards.
  accept(fix) {
    let entry = this.tags.get(fix.tag);
    if (!entry) {
      if (this.tags.size >= MAX_TAGS) {
        this.droppedTags += 1;
        return false;
      }
      entry = {};
      this.tags.set(fix.tag, entry);
    }
    const track = entry[fix.source];
    if (track && track.generation === this.generation) {
      const last = track.last;
      if (fix.run < last.run || (fix.run === last.run && fix.t < last.t)) return false;
      if (fix.run === last.run && fix.t === last.t && fix.x === last.x && fix.y === last.y) return false;
    }
    const sameRun = track && track.last.run === fix.run && fix.t >= track.last.t;
    const trail = sameRun ? track.trail : [];
    if (track && !sameRun && track.trail.length > 0) this.#trailsChanged(); // the old trail goes
    const point = { x: fix.x, y: fix.y, t: fix.t };
    if (this.trailLog.length >= TRAIL_LOG_MAX) this.#trailsChanged();
    this.trailLog.push({ source: fix.source, a: trail.length ? trail[trail.length - 1] : null, b: point });
    trail.push(point);
    this.lastT = fix.t;
    let drop = 0;
    while (drop < trail.length - 1 && fix.t - trail[drop].t > this.trailWindowS) drop += 1;
    drop = Math.max(drop, trail.length - TRAIL_MAX_POINTS);
    if (drop > 0) trail.splice(0, drop);
    entry[fix.source] = { last: fix, trail, generation: this.generation, receivedAt: Date.now() };
    this.version += 1;
    return true;
  }

  // Read-only copy for window.uwbfuse.lastFix: { tag: { uwb: {x,y,t}, fused: {x,y,t} } }.
  lastFixSnapshot() {
    const out = {};
    for (const [tag, entry] of this.tags) {
      out[tag] = {};
      for (const s of SOURCES) {
        const tr = entry[s];
        if (tr) out[tag][s] = Object.freeze({ x: tr.last.x, y: tr.last.y, t: tr.last.t, run: tr.last.run });
      }
      Object.freeze(out[tag]);
    }
    return Object.freeze(out);
  }
}
