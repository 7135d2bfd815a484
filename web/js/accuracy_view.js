// Accuracy charts: the error CDF of both sources, a histogram per source, and per reference point
// the scatter of fixes around the true point (in cm, same scale in every cell).
//
// Samples are the fixes that carry an error (the tag stood on a known point): the current run's
// stored fixes loaded over REST on (re)connect, then each new one from the stream. Bounded: at
// most MAX_SAMPLES per source, oldest dropped first (the count shown says so).

import { SOURCES } from './fix_state.js';
import { ecdf, histogram, binWidth, quantileSorted } from './chart_math.js';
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
  constructor({ cdf, histUwb, histFused, scatterGrid, summary }, samples) {
    this.el = { cdf, histUwb, histFused, scatterGrid, summary };
    this.samples = samples;
    this.refPoints = [];
    this.drawn = -1;
    this.scatterCanvases = new Map(); // point id -> canvas
    setInterval(() => this.redraw(), REDRAW_MS);
    new ResizeObserver(() => this.redraw(true)).observe(cdf);
  }

  setRefPoints(points) {
    this.refPoints = points || [];
    this.redraw(true);
  }

  redraw(force = false) {
    if (!force && this.drawn === this.samples.version) return;
    this.drawn = this.samples.version;
    const c = chartColors();
    const cm = {};
    for (const s of SOURCES) cm[s] = this.samples.bySource[s].map((p) => p.err * 100);
    const allMax = Math.max(0, ...SOURCES.map((s) => quantileSorted([...cm[s]].sort((a, b) => a - b), 1)).filter(Number.isFinite));

    drawChart(this.el.cdf, {
      x: { label: 'position error (cm)', min: 0 }, y: { label: 'fraction of fixes', min: 0, max: 1 },
      empty: 'no fixes at reference points yet',
      series: SOURCES.map((s) => ({ kind: 'step', color: c[s], points: ecdf(cm[s]), width: 2 })),
    });
    const width = binWidth(allMax, 20);
    for (const s of SOURCES) {
      const bins = histogram(cm[s], width);
      drawChart(s === 'uwb' ? this.el.histUwb : this.el.histFused, {
        x: { label: `${LABEL[s]} error (cm), bins of ${fixed(width, width < 1 ? 1 : 0)} cm`, min: 0, max: bins.length ? bins.length * width : 1 },
        y: { label: 'fixes', min: 0 }, empty: `no ${LABEL[s]} fixes at reference points yet`,
        series: [{ kind: 'bars', color: c[s], alpha: 0.85, points: bins.map((b) => [b.lo, b.count, b.hi]) }],
      });
    }
    this.#drawScatter(c);
    const parts = SOURCES.map((s) => {
      const sorted = [...cm[s]].sort((a, b) => a - b);
      return `${LABEL[s]}: ${count(sorted.length)} fixes, median ${fixed(quantileSorted(sorted, 0.5), 1)} cm, 95 % ${fixed(quantileSorted(sorted, 0.95), 1)} cm`;
    });
    if (this.samples.dropped) parts.push(`${count(this.samples.dropped)} oldest dropped (at most ${count(this.samples.max)} per source kept)`);
    this.el.summary.textContent = parts.join(' · ');
  }

  // One small equal-axis chart per reference point: offsets (fix - point) in cm, same range in all.
  #drawScatter(c) {
    const byPoint = new Map(this.refPoints.map((p) => [p.id, { p, uwb: [], fused: [] }]));
    let r = 1;
    for (const s of SOURCES) {
      for (const q of this.samples.bySource[s]) {
        const cell = byPoint.get(q.point);
        if (!cell) continue;
        const dx = (q.x - cell.p.x) * 100, dy = (q.y - cell.p.y) * 100;
        cell[s].push([dx, dy]);
        r = Math.max(r, Math.abs(dx), Math.abs(dy));
      }
    }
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
      drawChart(cv, {
        x: { label: 'dx (cm)', min: -r, max: r }, y: { label: 'dy (cm)', min: -r, max: r }, equal: true,
        empty: 'no fixes here yet',
        series: [
          { kind: 'points', color: c.uwb, points: uwb, radius: 1.5, alpha: 0.7 },
          { kind: 'points', color: c.fused, points: fused, radius: 1.5, alpha: 0.8 },
          { kind: 'cross', color: c.text, points: uwb.length + fused.length ? [[0, 0]] : [], width: 1.5 },
        ],
      });
    }
  }
}
