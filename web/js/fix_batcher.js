// Decodes stream messages (JSON text) into validated fixes and hands them on in batches: at most
// one batch per BATCH_MS, or sooner when BATCH_MAX fixes are waiting (the buffer is bounded).
// The page then does its per-fix work a few dozen times a second instead of once per message.
// A batch: { fixes: [parseFix() results], zoneEvents: [parseZoneEvent() results], messages, bad
// (not JSON, or not a valid fix or zone event), ignored (valid JSON of another type), decodeMs
// (time spent decoding them, for the benchmark) } -- every message is counted in exactly one of
// fixes, zoneEvents, bad and ignored. A frame of the batched
// stream (`?batch=1`, docs/api.md) is a JSON array of fix messages: each element counts as one
// message.

import { parseFix } from './fix_state.js';
import { parseZoneEvent } from './zone_state.js';

export const BATCH_MS = 16;
export const BATCH_MAX = 4096;

export class FixBatcher {
  constructor(emit, { ms = BATCH_MS, max = BATCH_MAX } = {}) {
    this.emit = emit;
    this.ms = ms;
    this.max = max;
    this.timer = null;
    this.#reset();
  }

  #reset() {
    this.fixes = [];
    this.zoneEvents = [];
    this.messages = 0;
    this.bad = 0;
    this.ignored = 0;
    this.decodeMs = 0;
  }

  push(text) {
    const t0 = performance.now();
    let msg = null;
    try { msg = JSON.parse(text); } catch { /* counted as bad below */ }
    if (Array.isArray(msg)) {
      for (const m of msg) this.#take(m);
      if (msg.length === 0) { this.messages += 1; this.bad += 1; } // an empty frame is no fix either
    } else {
      this.#take(msg);
    }
    this.decodeMs += performance.now() - t0;
    if (this.fixes.length >= this.max) this.flush();
    else if (this.timer === null) this.timer = setTimeout(() => this.flush(), this.ms);
  }

  #take(msg) {
    this.messages += 1;
    if (msg === null || typeof msg !== 'object' || Array.isArray(msg)) this.bad += 1;
    else if (msg.type === 'zone') {
      const ev = parseZoneEvent(msg);
      if (ev) this.zoneEvents.push(ev); else this.bad += 1;
    } else if (msg.type !== 'fix') this.ignored += 1;
    else {
      const fix = parseFix(msg);
      if (fix) this.fixes.push(fix); else this.bad += 1;
    }
  }

  // Hands on what is waiting now (also before a state change, so that order is kept).
  flush() {
    clearTimeout(this.timer);
    this.timer = null;
    if (this.messages === 0) return;
    const batch = { fixes: this.fixes, zoneEvents: this.zoneEvents, messages: this.messages, bad: this.bad, ignored: this.ignored, decodeMs: this.decodeMs };
    this.#reset();
    this.emit(batch);
  }
}
