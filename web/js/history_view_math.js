// Playback arithmetic, DOM-free (tested under node).

// Index of the first fix with ts > t (fixes sorted by ts): fixes[0..i) have happened by time t.
export function upperBound(fixes, t) {
  let lo = 0, hi = fixes.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (fixes[mid].ts <= t) lo = mid + 1; else hi = mid;
  }
  return lo;
}

// Index of the first fix with ts >= t.
export function lowerBound(fixes, t) {
  let lo = 0, hi = fixes.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (fixes[mid].ts < t) lo = mid + 1; else hi = mid;
  }
  return lo;
}

// The time a step shows, with fixes[0..shown) on screen. Forward: the next fix's time. Back: the
// time of the last fix before the shown time. Fixes often share a millisecond (a UWB and a fused
// fix from one range), so "the fix before the last shown" may be at the same time: it is skipped.
export function stepTime(fixes, shown, dir) {
  if (!fixes.length) return null;
  if (dir > 0) return fixes[Math.min(fixes.length - 1, shown)].ts;
  if (shown <= 1) return fixes[0].ts;
  const before = lowerBound(fixes, fixes[shown - 1].ts) - 1;
  return fixes[Math.max(0, before)].ts;
}
