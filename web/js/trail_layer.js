// The plan view's trails, drawn incrementally. Redrawing every point of 100 tags' trails each
// frame cost more than a 60 Hz frame in software rasterisation; here each point is drawn once.
//
// Time is cut into SLICES slices of trailWindowS / SLICES seconds of the run clock (the same
// clock FixState bounds trails by), each with its own offscreen canvas. A new point is drawn into
// the canvas of its slice at full opacity; the slice fades as it ages (alpha by age, the trail
// buckets of before), and when the clock enters a new slice the oldest canvas is cleared and
// reused. So a trail shows between (SLICES - 1) and SLICES slices, never more than the window.
// The slices change their opacity only at a slice boundary: then they are composited, with the
// grid underneath, into `base` (also when a late point lands in an older slice). A point of the
// current slice is drawn into its slice canvas (for later) and straight into `base` at the
// current slice's opacity, so a frame is one opaque copy of `base`, with no blending.
//
// Anything other than appends (zoom, pan, resize, layers, trail window, a trail starting over,
// the state cleared: FixState.trailEpoch) rebuilds all slices from the trails held in FixState.
// Points of another run's clock (older than the window, or ahead of "now") are not drawn.

import { SOURCES } from './fix_state.js';

export const SLICES = 5;
const UWB_ALPHA = 5 / 6; // UWB dots relative to the fused line, as the trail buckets had them
const DOT_PX = 3;        // CSS px: a UWB-only fix in a trail

// Opacity of the slice `age` slices old (0 = the current slice), for the fused line.
export function sliceAlpha(age) {
  return 0.12 + (0.6 * (SLICES - age)) / SLICES;
}

function canvasLike(ref) {
  const c = document.createElement('canvas');
  c.width = ref.width;
  c.height = ref.height;
  return c;
}

export class TrailLayer {
  constructor() {
    this.slots = [];     // SLICES canvases, each made when first drawn into (null until then); slot i holds slice index sliceOf[i]
    this.sliceOf = [];
    this.base = null;    // grid + slices older than the current one
    this.baseDirty = true;
    this.key = null;     // what the slices were drawn for; another key rebuilds them
    this.epoch = -1;
    this.cur = null;     // index of the current slice (run clock / slice length), or null
    this.sliceS = 1;
    this.rebuilds = 0;   // full redraws from the state (for tests and the benchmark)
  }

  // Brings the slices up to date with `state` and returns nothing; then drawInto() paints them.
  // `key` describes view, size, layers and colours; `geo` = {tf, dpr, rect, colors, layers, staticCanvas}.
  sync(state, key, geo) {
    const log = state.drainTrailLog();
    const sliceS = state.trailWindowS / SLICES;
    const fullKey = `${key}|${sliceS}`;
    if (fullKey !== this.key || state.trailEpoch !== this.epoch || !this.base ||
        this.base.width !== geo.staticCanvas.width || this.base.height !== geo.staticCanvas.height) {
      this.key = fullKey;
      this.epoch = state.trailEpoch;
      this.sliceS = sliceS;
      this.#rebuild(state, geo);
      return;
    }
    if (log.length === 0) return;
    const batch = new Map(); // slot -> {dots: [], segs: []}
    for (const { source, a, b } of log) {
      if (!geo.layers[source]) continue;
      let idx = Math.floor(b.t / this.sliceS);
      if (this.cur === null || idx < this.cur - 2 * SLICES) {
        // The clock started over (another run): start the slices over at the new clock.
        this.#rebuild(state, geo);
        return;
      }
      if (idx > this.cur) this.#advance(idx);
      const slot = this.#slotOf(idx);
      if (slot < 0) continue;
      if (idx !== this.cur) this.baseDirty = true;
      let bt = batch.get(slot);
      if (!bt) batch.set(slot, (bt = { dots: [], segs: [] }));
      if (source === 'uwb') bt.dots.push(b); else if (a) bt.segs.push(a, b);
    }
    for (const [slot, bt] of batch) {
      this.#drawInto(this.#slotCanvas(slot), bt, geo, 1);
      // Into base as well, unless base is composed again anyway (which takes the slot then).
      if (!this.baseDirty && this.sliceOf[slot] === this.cur) this.#drawInto(this.base, bt, geo, sliceAlpha(0), true);
    }
  }

  // Paints the grid with the trails over it onto ctx (device px).
  drawInto(ctx, geo) {
    if (this.baseDirty) this.#composeBase(geo);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(this.base, 0, 0);
  }

  #deviceRect({ rect, dpr }) {
    const x = Math.max(0, Math.floor(rect.x * dpr)), y = Math.max(0, Math.floor(rect.y * dpr));
    return { x, y, w: Math.max(1, Math.ceil((rect.x + rect.w) * dpr) - x), h: Math.max(1, Math.ceil((rect.y + rect.h) * dpr) - y) };
  }

  // Slot holding slice idx, or -1 if that slice is not kept (too old, or ahead of the clock).
  #slotOf(idx) {
    if (this.cur === null || idx > this.cur || idx <= this.cur - SLICES) return -1;
    const slot = ((idx % SLICES) + SLICES) % SLICES;
    return this.sliceOf[slot] === idx ? slot : -1;
  }

  // The clock moved into slice idx: the slots of slices now out of the window are cleared.
  #advance(idx) {
    const from = this.cur === null ? idx - SLICES + 1 : Math.max(this.cur + 1, idx - SLICES + 1);
    for (let i = from; i <= idx; i++) {
      const slot = ((i % SLICES) + SLICES) % SLICES;
      const c = this.slots[slot];
      if (c) c.getContext('2d').clearRect(0, 0, c.width, c.height);
      this.sliceOf[slot] = i;
    }
    this.cur = idx;
    this.baseDirty = true;
  }

  // Draws dots and segments onto canvas c at opacity `alpha` (UWB dots at UWB_ALPHA of it). Into
  // a slice at full opacity, segments have round caps (the same pixels whether drawn at once or one
  // by one); straight into base (`clip`: the plot only) butt caps, because overlapping caps of
  // segments drawn in different frames would add up to darker beads at every fix.
  #drawInto(c, { dots, segs }, { dpr, tf, colors, rect }, alpha, clip = false) {
    const ctx = c.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    if (clip) {
      ctx.save();
      ctx.beginPath();
      ctx.rect(rect.x, rect.y, rect.w, rect.h);
      ctx.clip();
    }
    if (dots.length) {
      ctx.globalAlpha = alpha * UWB_ALPHA;
      ctx.fillStyle = colors.uwb;
      const h = DOT_PX / 2;
      for (const p of dots) { const [px, py] = tf.toPx(p.x, p.y); ctx.fillRect(px - h, py - h, DOT_PX, DOT_PX); }
    }
    if (segs.length) {
      ctx.globalAlpha = alpha;
      ctx.strokeStyle = colors.fused;
      ctx.lineWidth = 2;
      ctx.lineCap = clip ? 'butt' : 'round';
      ctx.beginPath();
      for (let i = 0; i < segs.length; i += 2) {
        const [x0, y0] = tf.toPx(segs[i].x, segs[i].y), [x1, y1] = tf.toPx(segs[i + 1].x, segs[i + 1].y);
        ctx.moveTo(x0, y0); ctx.lineTo(x1, y1);
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
    if (clip) ctx.restore();
  }

  // Slot i's canvas, made at the size of base on first use: a slice canvas is a few MB, and the
  // first frames after a load (the tags' last fixes, one point each) use one or two of them.
  #slotCanvas(i) {
    return this.slots[i] || (this.slots[i] = canvasLike(this.base));
  }

  #rebuild(state, geo) {
    this.rebuilds += 1;
    const ref = geo.staticCanvas;
    if (!this.base || this.base.width !== ref.width || this.base.height !== ref.height) {
      this.slots = new Array(SLICES).fill(null);
      this.base = canvasLike(ref);
    } else {
      for (const c of this.slots) if (c) c.getContext('2d').clearRect(0, 0, c.width, c.height);
    }
    this.cur = null;
    this.sliceOf = new Array(SLICES).fill(null);
    this.baseDirty = true;
    state.drainTrailLog(); // everything is in the trails now
    if (state.lastT === null) return;
    this.#advance(Math.floor(state.lastT / this.sliceS));
    const batch = new Map();
    for (const entry of state.tags.values()) {
      for (const s of SOURCES) {
        const tr = entry[s];
        if (!tr || !geo.layers[s]) continue;
        const trail = tr.trail;
        for (let i = 0; i < trail.length; i++) {
          const slot = this.#slotOf(Math.floor(trail[i].t / this.sliceS));
          if (slot < 0) continue;
          let bt = batch.get(slot);
          if (!bt) batch.set(slot, (bt = { dots: [], segs: [] }));
          if (s === 'uwb') bt.dots.push(trail[i]); else if (i > 0) bt.segs.push(trail[i - 1], trail[i]);
        }
      }
    }
    for (const [slot, bt] of batch) this.#drawInto(this.#slotCanvas(slot), bt, geo, 1);
  }

  // base = the grid, then the slices, oldest first, each at the opacity of its age, in the plot only.
  #composeBase(geo) {
    this.baseDirty = false;
    const ctx = this.base.getContext('2d');
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.globalAlpha = 1;
    ctx.drawImage(geo.staticCanvas, 0, 0);
    if (this.cur === null) return;
    const r = this.#deviceRect(geo);
    for (let age = SLICES - 1; age >= 0; age--) {
      const slot = this.#slotOf(this.cur - age);
      if (slot < 0 || !this.slots[slot]) continue;
      ctx.globalAlpha = sliceAlpha(age);
      ctx.drawImage(this.slots[slot], r.x, r.y, r.w, r.h, r.x, r.y, r.w, r.h);
    }
    ctx.globalAlpha = 1;
  }
}
