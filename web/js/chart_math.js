// Pure numbers behind the charts (no DOM, tested under node): the empirical CDF, its quantile
// marks and value at a point, histogram bins, axis ranges and ticks for linear, log and symmetric
// axes, and the IEEE 952 Allan-deviation lines.

import { niceStep, ticks } from './plan_geometry.js';

// Empirical CDF of finite values: sorted x with F(x) = rank / n (a step function, F = 1 at the max).
export function ecdf(values) {
  const xs = values.filter(Number.isFinite).sort((a, b) => a - b);
  const n = xs.length;
  return xs.map((x, i) => [x, (i + 1) / n]);
}

// The q-quantile (0..1) of sorted values, the smallest x with F(x) >= q (matches ecdf()).
export function quantileSorted(sorted, q) {
  if (sorted.length === 0) return NaN;
  const i = Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1));
  return sorted[i];
}

// F(x) of the empirical CDF of sorted values: the share of values <= x (0 before the first).
export function cdfAt(sorted, x) {
  if (sorted.length === 0) return NaN;
  let lo = 0, hi = sorted.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (sorted[mid] <= x) lo = mid + 1; else hi = mid;
  }
  return lo / sorted.length;
}

// The marks drawn on a CDF: [{q, value, text}] for the median and the 95 % point, in cm.
export function cdfMarks(sorted, qs = [0.5, 0.95]) {
  if (sorted.length === 0) return [];
  return qs.map((q) => {
    const value = quantileSorted(sorted, q);
    return { q, value, text: `${q === 0.5 ? 'median' : `${Math.round(q * 100)} %`} ${value.toFixed(1)} cm` };
  });
}

// Histogram with bins of width `width` starting at 0 (errors are >= 0): [{lo, hi, count}].
// At most maxBins bins; values beyond the last bin are counted in it (it says "and above").
export function histogram(values, width, maxBins = 200) {
  const finite = values.filter(Number.isFinite);
  if (finite.length === 0 || !(width > 0)) return [];
  const top = Math.max(...finite);
  const nb = Math.max(1, Math.min(maxBins, Math.floor(top / width) + 1));
  const bins = Array.from({ length: nb }, (_, i) => ({ lo: i * width, hi: (i + 1) * width, count: 0 }));
  for (const v of finite) bins[Math.min(nb - 1, Math.max(0, Math.floor(v / width)))].count += 1;
  return bins;
}

// A bin width of 1, 2 or 5 x 10^k giving about `target` bins over [0, max].
export function binWidth(max, target = 20) {
  if (!(max > 0)) return 1;
  return niceStep(max, target, 1);
}

// Bins of one source's errors: a 1-2-5 width giving about `target` bins over [0, p99] of those
// values, and as many bins as reach the p99. The 1 % above (one far outlier would otherwise
// squeeze every other bar into the first) are counted in the last bin: `overflow` says how many.
// {width, bins, top (p99), overflow}; no bins without values.
export function errorBins(values, target = 20) {
  const sorted = values.filter(Number.isFinite).sort((a, b) => a - b);
  if (sorted.length === 0) return { width: 1, bins: [], top: NaN, overflow: 0 };
  const top = quantileSorted(sorted, 0.99);
  const width = binWidth(top > 0 ? top : sorted.at(-1), target);
  const nb = Math.max(1, Math.floor(top / width + 1e-9) + 1);
  const bins = histogram(sorted, width, nb);
  const overflow = sorted.filter((v) => Math.floor(v / width) >= nb).length;
  return { width, bins, top, overflow };
}

// An axis symmetric about 0 showing offsets up to maxAbs: a margin of `margin` (a fraction), then
// up to the next multiple of a 1-2-5 step that gives about `perSide` ticks each side of 0.
// {min, max, step}; at least +-minHalf (a scatter of one exact fix still has a scale).
export function symmetricRange(maxAbs, { margin = 0.1, perSide = 3, minHalf = 0.5 } = {}) {
  const want = Math.max(minHalf, Number.isFinite(maxAbs) ? Math.abs(maxAbs) * (1 + margin) : 0);
  const step = niceStep(want, perSide, 1);
  const half = Number((Math.ceil(want / step - 1e-9) * step).toPrecision(12)); // 0.6, not 0.6000000000000001
  return { min: -half, max: half, step };
}

// Linear axis: a range padded to nice ticks.
export function linearAxis(min, max, pixels, targetPx = 60) {
  if (!Number.isFinite(min) || !Number.isFinite(max)) { min = 0; max = 1; }
  if (max - min < 1e-12) { const c = min; min = c - 0.5 * (Math.abs(c) || 1); max = c + 0.5 * (Math.abs(c) || 1); }
  const step = niceStep(max - min, pixels, targetPx);
  const lo = Math.floor(min / step + 1e-9) * step, hi = Math.ceil(max / step - 1e-9) * step;
  return { min: lo, max: hi, step, ticks: ticks(lo, hi, step), log: false };
}

// Log axis: whole decades covering [min, max] (both > 0), ticks at the powers of ten.
export function logAxis(min, max) {
  const lo = Math.floor(Math.log10(min)), hi = Math.max(lo + 1, Math.ceil(Math.log10(max)));
  const t = [];
  for (let k = lo; k <= hi; k++) t.push(10 ** k);
  return { min: 10 ** lo, max: 10 ** hi, ticks: t, log: true };
}

// IEEE Std 952-1997 Annex C: the Allan deviation of each noise term alone, sigma(tau):
//   quantization Q:        sqrt(3) Q / tau          (slope -1)
//   angle random walk N:   N / sqrt(tau)            (slope -1/2)
//   bias instability B:    B sqrt(2 ln 2 / pi)      (flat, the "flicker floor")
//   rate random walk K:    K sqrt(tau / 3)          (slope +1/2)
//   rate ramp R:           R tau / sqrt(2)          (slope +1)
// Terms are in SI (rad, rad/s^0.5 ...); `scale` converts the result to the curve's units.
export const ALLAN_TERMS = [
  { key: 'quantization', symbol: 'Q', line: (v, tau) => Math.sqrt(3) * v / tau },
  { key: 'angle_random_walk', symbol: 'N', line: (v, tau) => v / Math.sqrt(tau) },
  { key: 'bias_instability', symbol: 'B', line: (v) => v * Math.sqrt(2 * Math.LN2 / Math.PI) },
  { key: 'rate_random_walk', symbol: 'K', line: (v, tau) => v * Math.sqrt(tau / 3) },
  { key: 'rate_ramp', symbol: 'R', line: (v, tau) => v * tau / Math.SQRT2 },
];

// Points of each fitted term's line over [tauMin, tauMax] (log-spaced), for the terms present.
export function allanLines(siTerms, tauMin, tauMax, scale = 1, points = 24) {
  const out = [];
  for (const term of ALLAN_TERMS) {
    const v = siTerms[term.key];
    if (!Number.isFinite(v) || v <= 0) continue;
    const pts = [];
    for (let i = 0; i < points; i++) {
      const tau = tauMin * (tauMax / tauMin) ** (i / (points - 1));
      pts.push([tau, term.line(v, tau) * scale]);
    }
    out.push({ ...term, value: v, points: pts });
  }
  return out;
}
