// A small hand-written canvas chart: linear or log axes with ticks, a grid and axis titles in
// their units, and series drawn as lines, steps, points, bars or labelled marks. One function,
// drawChart(), that redraws the whole chart (charts here change at most a few times a second, so
// no retained scene).
// Colours come from the same CSS custom properties as the plan view.

import { linearAxis, logAxis } from './chart_math.js';
import { stepDigits, ticks } from './plan_geometry.js';

const PAD = { left: 62, right: 14, top: 12, bottom: 42 };

function cssVar(name, fallback) {
  return getComputedStyle(document.documentElement).getPropertyValue(name).trim() || fallback;
}

export function chartColors() {
  return {
    bg: cssVar('--plan-bg', '#fff'), grid: cssVar('--plan-grid', '#e5e7eb'), frame: cssVar('--plan-grid-major', '#cbd5e1'),
    text: cssVar('--plan-text', '#1f2937'), uwb: cssVar('--c-uwb', '#d55e00'), fused: cssVar('--c-fused', '#0072b2'),
    ref: cssVar('--c-ref', '#6b7280'), accent: cssVar('--c-accent', '#009e73'),
  };
}

// Sizes the backing store to CSS size x devicePixelRatio; returns the CSS size.
export function fitCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.floor(canvas.clientWidth)), h = Math.max(1, Math.floor(canvas.clientHeight));
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
  }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, w, h };
}

function tickText(v, axis) {
  if (axis.log) {
    const k = Math.round(Math.log10(v));
    return k >= -2 && k <= 3 ? String(10 ** k >= 1 ? 10 ** k : Number((10 ** k).toFixed(-k))) : `1e${k}`;
  }
  return v.toFixed(stepDigits(axis.step));
}

function rangeOf(series, i, positiveOnly) {
  let lo = Infinity, hi = -Infinity;
  for (const s of series) {
    for (const p of s.points) {
      const v = p[i];
      if (!Number.isFinite(v) || (positiveOnly && v <= 0)) continue;
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
    if (s.kind === 'bars' && i === 1) lo = Math.min(lo, 0);
  }
  return [lo, hi];
}

// An axis exactly [min, max] with ticks every `step` (the caller chose the range: no padding).
function fixedAxis(min, max, step) {
  return { min, max, step, ticks: ticks(min, max, step), log: false };
}

// spec: { x: {label, log, min, max, step}, y: {...}, series: [{kind, color, points, dash, width, radius, label}],
//         equal: bool (same scale on both axes), empty: text shown when there is no data }
// An axis with min, max and step is drawn exactly so (with `equal`, only widened to keep the
// scale); otherwise it is padded to nice ticks.
// Returns the transform {toPx, rect} (useful for hover and tests) or null when nothing was drawn.
export function drawChart(canvas, spec) {
  const { ctx, w, h } = fitCanvas(canvas);
  const c = chartColors();
  ctx.fillStyle = c.bg;
  ctx.fillRect(0, 0, w, h);
  const u = Math.min(1.5, Math.max(0.85, (parseFloat(getComputedStyle(document.documentElement).fontSize) || 16) / 16));
  const rect = { x: PAD.left * u, y: PAD.top * u, w: w - (PAD.left + PAD.right) * u, h: h - (PAD.top + PAD.bottom) * u };
  const font = (px, wt = 400) => `${wt} ${Math.round(px * u)}px system-ui, sans-serif`;
  const hasData = spec.series.some((s) => s.points.length > 0);
  if (!hasData || rect.w < 40 || rect.h < 40) {
    ctx.fillStyle = c.text;
    ctx.font = font(13);
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.fillText(spec.empty || 'no data', w / 2, h / 2);
    return null;
  }
  const axisFor = (key, i, pixels) => {
    const a = spec[key];
    let [lo, hi] = rangeOf(spec.series, i, a.log);
    if (Number.isFinite(a.min)) lo = a.min;
    if (Number.isFinite(a.max)) hi = a.max;
    if (!a.log && Number.isFinite(a.step) && Number.isFinite(a.min) && Number.isFinite(a.max)) return fixedAxis(lo, hi, a.step);
    return a.log ? logAxis(lo, hi) : linearAxis(lo, hi, pixels);
  };
  let ax = axisFor('x', 0, rect.w), ay = axisFor('y', 1, rect.h);
  if (spec.equal) {
    // Same metres per pixel on both axes: widen the narrower range about its centre.
    const s = Math.max((ax.max - ax.min) / rect.w, (ay.max - ay.min) / rect.h);
    const cx = (ax.min + ax.max) / 2, cy = (ay.min + ay.max) / 2;
    if (Number.isFinite(spec.x.step) && Number.isFinite(spec.y.step)) {
      // Chosen ranges: widen the narrower about its centre, but do not round it out to other
      // ticks (that is what made a scatter of 20 cm offsets span +-120 cm).
      ax = fixedAxis(cx - (s * rect.w) / 2, cx + (s * rect.w) / 2, spec.x.step);
      ay = fixedAxis(cy - (s * rect.h) / 2, cy + (s * rect.h) / 2, spec.y.step);
    } else {
      ax = linearAxis(cx - (s * rect.w) / 2, cx + (s * rect.w) / 2, rect.w);
      ay = linearAxis(cy - (s * rect.h) / 2, cy + (s * rect.h) / 2, rect.h);
      const s2 = Math.max((ax.max - ax.min) / rect.w, (ay.max - ay.min) / rect.h);
      ax = { ...ax, min: cx - (s2 * rect.w) / 2, max: cx + (s2 * rect.w) / 2 };
      ay = { ...ay, min: cy - (s2 * rect.h) / 2, max: cy + (s2 * rect.h) / 2 };
      ax.ticks = ax.ticks.filter((t) => t >= ax.min - 1e-12 && t <= ax.max + 1e-12);
      ay.ticks = ay.ticks.filter((t) => t >= ay.min - 1e-12 && t <= ay.max + 1e-12);
    }
  }
  const map = (a, v, p0, len, flip) => {
    const f = a.log ? (Math.log10(v) - Math.log10(a.min)) / (Math.log10(a.max) - Math.log10(a.min)) : (v - a.min) / (a.max - a.min);
    return flip ? p0 + len - f * len : p0 + f * len;
  };
  const toPx = (x, y) => [map(ax, x, rect.x, rect.w, false), map(ay, y, rect.y, rect.h, true)];

  // Grid, ticks, frame.
  ctx.lineWidth = 1;
  ctx.strokeStyle = c.grid;
  ctx.beginPath();
  for (const t of ax.ticks) { const x = Math.round(toPx(t, ay.log ? ay.min : 0)[0]) + 0.5; ctx.moveTo(x, rect.y); ctx.lineTo(x, rect.y + rect.h); }
  for (const t of ay.ticks) { const y = Math.round(toPx(ax.log ? ax.min : 0, t)[1]) + 0.5; ctx.moveTo(rect.x, y); ctx.lineTo(rect.x + rect.w, y); }
  ctx.stroke();
  ctx.strokeStyle = c.frame;
  ctx.strokeRect(rect.x + 0.5, rect.y + 0.5, rect.w - 1, rect.h - 1);
  ctx.fillStyle = c.text;
  ctx.font = font(11);
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  // In a narrow chart the x labels would run into each other: label every k-th tick (multiples of
  // k steps, so 0 keeps its label); the grid keeps every line.
  let every = 1;
  if (!ax.log && ax.ticks.length > 1) {
    const room = Math.abs(toPx(ax.ticks[1], 0)[0] - toPx(ax.ticks[0], 0)[0]);
    const widest = Math.max(...ax.ticks.map((t) => ctx.measureText(tickText(t, ax)).width));
    every = Math.max(1, Math.ceil((widest + 6 * u) / Math.max(1, room)));
  }
  for (const t of ax.ticks) {
    if (every > 1 && Math.round(t / ax.step) % every !== 0) continue;
    ctx.fillText(tickText(t, ax), toPx(t, ay.log ? ay.min : 0)[0], rect.y + rect.h + 4 * u);
  }
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  for (const t of ay.ticks) ctx.fillText(tickText(t, ay), rect.x - 5 * u, toPx(ax.log ? ax.min : 0, t)[1]);
  ctx.font = font(12, 600);
  ctx.textAlign = 'center';
  ctx.textBaseline = 'bottom';
  ctx.fillText(spec.x.label, rect.x + rect.w / 2, h - 2 * u);
  ctx.save();
  ctx.translate(12 * u, rect.y + rect.h / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = 'middle';
  ctx.fillText(spec.y.label, 0, 0);
  ctx.restore();

  ctx.save();
  ctx.beginPath();
  ctx.rect(rect.x, rect.y, rect.w, rect.h);
  ctx.clip();
  for (const s of spec.series) drawSeries(ctx, s, toPx, ax, ay, rect, u);
  ctx.restore();
  // Mark labels after the clip: a label near the top may reach into the padding.
  ctx.font = font(11, 600);
  for (const s of spec.series) if (s.kind === 'marks') drawMarkLabels(ctx, s, toPx, rect, u);
  return { toPx, rect, ax, ay };
}

// Each mark's text beside its dot, above it (or below with s.below, so two sources' marks at
// the same height do not overlap), towards the inside of the plot.
function drawMarkLabels(ctx, s, toPx, rect, u) {
  ctx.fillStyle = s.color;
  for (const [x, y, text] of s.points) {
    if (!Number.isFinite(x) || !Number.isFinite(y) || !text) continue;
    const [px, py] = toPx(x, y);
    const right = px > rect.x + rect.w * 0.6;
    ctx.textAlign = right ? 'right' : 'left';
    ctx.textBaseline = s.below ? 'top' : 'bottom';
    ctx.fillText(text, px + (right ? -6 : 6) * u, py + (s.below ? 4 : -4) * u);
  }
}

function drawSeries(ctx, s, toPx, ax, ay, rect, u) {
  const pts = s.points.filter(([x, y]) => Number.isFinite(x) && Number.isFinite(y) && (!ax.log || x > 0) && (!ay.log || y > 0));
  ctx.globalAlpha = s.alpha ?? 1;
  ctx.strokeStyle = s.color;
  ctx.fillStyle = s.color;
  ctx.lineWidth = (s.width ?? 2) * u;
  ctx.setLineDash(s.dash ? s.dash.map((d) => d * u) : []);
  if (s.kind === 'points') {
    const r = (s.radius ?? 2) * u;
    for (const [x, y] of pts) {
      const [px, py] = toPx(x, y);
      ctx.fillRect(px - r, py - r, 2 * r, 2 * r);
    }
  } else if (s.kind === 'bars') {
    // points are [lo, count, hi]: a bar from lo to hi.
    for (const [lo, cnt, hi] of s.points) {
      const [x0, y0] = toPx(lo, cnt), [x1] = toPx(hi, cnt), [, yb] = toPx(lo, 0);
      ctx.fillRect(x0 + 0.5, y0, Math.max(1, x1 - x0 - 1), yb - y0);
    }
  } else if (s.kind === 'marks') {
    // points are [x, y, text]: a dashed drop line from (x, y) to the x axis and a dot at (x, y).
    for (const [x, y] of pts) {
      const [px, py] = toPx(x, y), [, yb] = toPx(x, ay.log ? ay.min : 0);
      ctx.setLineDash([4 * u, 3 * u]);
      ctx.lineWidth = 1.25 * u;
      ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(px, yb); ctx.stroke();
      ctx.setLineDash([]);
      ctx.beginPath(); ctx.arc(px, py, 3 * u, 0, 2 * Math.PI); ctx.fill();
    }
  } else if (s.kind === 'cross') {
    const r = (s.radius ?? 6) * u;
    for (const [x, y] of pts) {
      const [px, py] = toPx(x, y);
      ctx.beginPath(); ctx.moveTo(px - r, py); ctx.lineTo(px + r, py); ctx.moveTo(px, py - r); ctx.lineTo(px, py + r); ctx.stroke();
    }
  } else {
    ctx.beginPath();
    pts.forEach(([x, y], i) => {
      const [px, py] = toPx(x, y);
      if (i === 0) { ctx.moveTo(px, py); return; }
      if (s.kind === 'step') ctx.lineTo(px, toPx(pts[i - 1][0], pts[i - 1][1])[1]);
      ctx.lineTo(px, py);
    });
    ctx.stroke();
  }
  ctx.setLineDash([]);
  ctx.globalAlpha = 1;
}
