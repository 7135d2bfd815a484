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
