// Accuracy charts: the error CDF of both sources (median and 95 % marked, a readout under the
// pointer), a histogram per source (bins of its own errors), and per reference point the scatter
// of fixes around the true point (in cm, same scale in every cell, fitted to the offsets shown).
//
// Samples are the fixes that carry an error (the tag stood on a known point): the current run's
// stored fixes loaded over REST on (re)connect, then each new one from the stream. Bounded: at
// most MAX_SAMPLES per source, oldest dropped first (the count shown says so).

import { SOURCES } from './fix_state.js';
import { ecdf, errorBins, quantileSorted, cdfAt, cdfMarks, symmetricRange } from './chart_math.js';
import { drawChart, chartColors } from './chart.js';
import { count, fixed } from './format.js';

export const MAX_SAMPLES = 50000;
const REDRAW_MS = 1000;
const LABEL = { uwb: 'UWB-only', fused: 'EKF fused' };

export class ErrorSamples {
  constructor(max = MAX_SAMPLES) {
    this.max = max;
    this.run = null;
    this.bySource = { uwb: [], fused: [] }; // {x, y, err, point}
    this.keys = new Set();                   // run|tag|source|t of each held fix: REST load and stream
                                             // overlap, and stream messages carry no database id
    this.dropped = 0;
    this.version = 0;
  }

  // Switches to another run, keeping what is already held of that run: fixes that came over the
  // stream before the run was known may not be committed yet, so a REST load would miss them.
  reset(run) {
    this.run = run;
    this.keys.clear();
    for (const s of SOURCES) {
      this.bySource[s] = this.bySource[s].filter((q) => q.run === run);
      for (const q of this.bySource[s]) this.keys.add(q.key);
    }
    this.dropped = 0;
    this.version += 1;
  }

  // Takes a parsed fix (fix_state.parseFix) if it has an error and a reference point.
  add(f) {
    if (f.err === null || f.refPoint === null || !SOURCES.includes(f.source)) return false;
    if (this.run !== null && f.run !== this.run) return false;
    const key = `${f.run}|${f.tag}|${f.source}|${f.t}`;
    if (this.keys.has(key)) return false;
    this.keys.add(key);
    const list = this.bySource[f.source];
    list.push({ x: f.x, y: f.y, err: f.err, point: f.refPoint, key, run: f.run });
    // Dropped a tenth at a time, so the cost per fix stays constant (no shift() per fix).
    if (list.length > this.max) {
      const old = list.splice(0, list.length - Math.floor(this.max * 0.9));
      for (const o of old) this.keys.delete(o.key);
      this.dropped += old.length;
    }
    this.version += 1;
    return true;
  }
}

export class AccuracyView {
  constructor({ cdf, cdfHover, histUwb, histFused, scatterGrid, summary }, samples) {
    this.el = { cdf, cdfHover, histUwb, histFused, scatterGrid, summary };
    this.samples = samples;
    this.refPoints = [];
    this.drawn = -1;
    this.scatterCanvases = new Map(); // point id -> canvas
    this.sorted = { uwb: [], fused: [] }; // errors in cm, of the last redraw (the hover reads them)
    this.cdfTf = null;                    // the CDF's axes as last drawn
    this.hoverAt = null;                  // pointer position over the CDF, kept across redraws
    // What was handed to the canvases, for tests and the console (window.uwbfuse.accuracy).
    this.info = { hist: {}, scatter: null, cdf: { marks: [] } };
    setInterval(() => this.redraw(), REDRAW_MS);
    new ResizeObserver(() => this.redraw(true)).observe(cdf);
    cdf.addEventListener('pointermove', (ev) => { this.hoverAt = { x: ev.offsetX, y: ev.offsetY }; this.#renderHover(); });
    cdf.addEventListener('pointerleave', () => { this.hoverAt = null; this.#renderHover(); });
  }

  setRefPoints(points) {
    this.refPoints = points || [];
    this.redraw(true);
  }

  redraw(force = false) {
    if (!force && this.drawn === this.samples.version) return;
    this.drawn = this.samples.version;
    const c = chartColors();
    const sorted = {};
    for (const s of SOURCES) sorted[s] = this.samples.bySource[s].map((p) => p.err * 100).sort((a, b) => a - b);
    this.sorted = sorted;
    this.info = { hist: {}, scatter: null, cdf: { marks: [] } };

    const marks = SOURCES.flatMap((s) => cdfMarks(sorted[s]).map((m) => ({ source: s, ...m })));
    this.info.cdf.marks = marks;
    this.cdfTf = drawChart(this.el.cdf, {
      x: { label: 'position error (cm)', min: 0 }, y: { label: 'fraction of fixes', min: 0, max: 1 },
      empty: 'no fixes at reference points yet',
      series: [
        ...SOURCES.map((s) => ({ kind: 'step', color: c[s], points: ecdf(sorted[s]), width: 2 })),
        ...SOURCES.map((s, i) => ({ kind: 'marks', color: c[s], below: i === 1,
          points: marks.filter((m) => m.source === s).map((m) => [m.value, m.q, m.text]) })),
      ],
    });
    this.#renderHover();
    // Each source its own bins: the fused errors are a fraction of the UWB ones, and bins sized
    // for the UWB put every fused fix in the first bar.
    for (const s of SOURCES) {
      const { width, bins, overflow } = errorBins(sorted[s], 20);
      const top = bins.length * width;
      const w = fixed(width, width < 0.1 ? 2 : width < 1 ? 1 : 0);
      const label = `error (cm), bins of ${w} cm`;
      // The 1 % beyond the 99th percentile is in the last bar: the caption says how many.
      const note = overflow ? `Histogram, ${LABEL[s]}: the last bar also holds ${count(overflow)} ${overflow === 1 ? 'fix' : 'fixes'} ≥ ${fixed(top, width < 1 ? 1 : 0)} cm`
        : `Histogram, ${LABEL[s]}`;
      this.info.hist[s] = { edges: bins.length ? [0, ...bins.map((b) => b.hi)] : [], counts: bins.map((b) => b.count), width, overflow, label, note };
      const canvas = s === 'uwb' ? this.el.histUwb : this.el.histFused;
      const caption = canvas.parentElement.querySelector('figcaption');
      if (caption && caption.textContent !== note) caption.textContent = note;
      drawChart(canvas, {
        x: { label, min: 0, max: bins.length ? top : 1 },
        y: { label: 'fixes', min: 0 }, empty: `no ${LABEL[s]} fixes at reference points yet`,
        series: [{ kind: 'bars', color: c[s], alpha: 0.85, points: bins.map((b) => [b.lo, b.count, b.hi]) }],
      });
    }
    this.#drawScatter(c);
    const parts = SOURCES.map((s) => `${LABEL[s]}: ${count(sorted[s].length)} fixes, median ${fixed(quantileSorted(sorted[s], 0.5), 1)} cm, ` +
      `95 % ${fixed(quantileSorted(sorted[s], 0.95), 1)} cm`);
    if (this.samples.dropped) parts.push(`${count(this.samples.dropped)} oldest dropped (at most ${count(this.samples.max)} per source kept)`);
    this.el.summary.textContent = parts.join(' · ');
  }

  // The CDF's readout: the error under the pointer and each source's share of fixes at or below
  // it (the share is that of the error as printed, to 0.1 cm, so the two agree).
  #renderHover() {
    const box = this.el.cdfHover, tf = this.cdfTf, at = this.hoverAt;
    if (!box) return;
    if (!tf || !at || at.x < tf.rect.x || at.x > tf.rect.x + tf.rect.w || at.y < tf.rect.y || at.y > tf.rect.y + tf.rect.h) {
      box.hidden = true;
      return;
    }
    const x = Math.max(0, tf.ax.min + ((at.x - tf.rect.x) / tf.rect.w) * (tf.ax.max - tf.ax.min));
    const shown = Number(x.toFixed(1));
    const lines = [`error ${shown.toFixed(1)} cm`,
      ...SOURCES.map((s) => `${LABEL[s]} ${this.sorted[s].length ? (cdfAt(this.sorted[s], shown) * 100).toFixed(1) : '\u2013'} % of fixes`)];
    box.replaceChildren(...lines.map((t) => { const d = document.createElement('div'); d.textContent = t; return d; }));
    box.hidden = false;
    const parent = box.parentElement.getBoundingClientRect();
    const cv = this.el.cdf.getBoundingClientRect();
    const left = cv.left - parent.left + at.x, top = cv.top - parent.top + at.y;
    box.style.left = `${Math.max(4, Math.min(left + 14, parent.width - box.offsetWidth - 4))}px`;
    box.style.top = `${Math.max(4, Math.min(top + 14, parent.height - box.offsetHeight - 4))}px`;
  }

  // One small equal-axis chart per reference point: offsets (fix - point) in cm, same range in all,
  // symmetric about 0 and fitted to the largest offset in any cell (plus a margin, to a round tick).
  #drawScatter(c) {
    const byPoint = new Map(this.refPoints.map((p) => [p.id, { p, uwb: [], fused: [] }]));
    let r = 0;
    for (const s of SOURCES) {
      for (const q of this.samples.bySource[s]) {
        const cell = byPoint.get(q.point);
        if (!cell) continue;
        const dx = (q.x - cell.p.x) * 100, dy = (q.y - cell.p.y) * 100;
        cell[s].push([dx, dy]);
        r = Math.max(r, Math.abs(dx), Math.abs(dy));
      }
    }
    const range = symmetricRange(r);
    const grid = this.el.scatterGrid;
    for (const [id, cv] of this.scatterCanvases) {
      if (!byPoint.has(id)) { cv.parentElement.remove(); this.scatterCanvases.delete(id); }
    }
    for (const { p, uwb, fused } of byPoint.values()) {
      let cv = this.scatterCanvases.get(p.id);
      if (!cv) {
        const fig = document.createElement('figure');
        fig.className = 'scatter-cell';
        cv = document.createElement('canvas');
        cv.dataset.point = String(p.id);
        const cap = document.createElement('figcaption');
        fig.append(cv, cap);
        grid.append(fig);
        this.scatterCanvases.set(p.id, cv);
      }
      cv.setAttribute('role', 'img');
      cv.setAttribute('aria-label', `Point ${p.name}: ${uwb.length} UWB-only and ${fused.length} fused fixes around the true position`);
      cv.nextElementSibling.textContent = `${p.name} (${fixed(p.x, 2)}, ${fixed(p.y, 2)}) m · UWB ${uwb.length}, fused ${fused.length}`;
      const drawn = drawChart(cv, {
        x: { label: 'dx (cm)', ...range }, y: { label: 'dy (cm)', ...range }, equal: true,
        empty: 'no fixes here yet',
        series: [
          { kind: 'points', color: c.uwb, points: uwb, radius: 1.5, alpha: 0.7 },
          { kind: 'points', color: c.fused, points: fused, radius: 1.5, alpha: 0.8 },
          { kind: 'cross', color: c.text, points: uwb.length + fused.length ? [[0, 0]] : [], width: 1.5 },
        ],
      });
      if (drawn && !this.info.scatter) {
        this.info.scatter = { x: { min: drawn.ax.min, max: drawn.ax.max }, y: { min: drawn.ay.min, max: drawn.ay.max },
          step: range.step, maxOffset: r, label: 'dx (cm), dy (cm)' };
      }
    }
  }
}
