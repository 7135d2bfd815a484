// When the side view is worth showing, and its axes: DOM-free, tested under node. A site is "3D"
// when its anchors span height, or a fix is well determined away from the anchors' height; on a
// flat site (every anchor on one level, the tag at their height) a side view would be one line.

export const THREE_D_SPAN_M = 0.5;     // m of height difference that makes a site 3D
const WELL_DETERMINED_SIGMA_M = 0.25;  // m: a fix's z counts only with a 1-sigma below this

// {threeD, why}: why in words ("anchors span 2.10 m of height", "T0 at 1.42 m, 1.12 m above the
// anchors"), or why not.
export function heightVerdict(anchors, fixes) {
  const zs = anchors.map((a) => a.z).filter(Number.isFinite);
  if (zs.length) {
    const span = Math.max(...zs) - Math.min(...zs);
    if (span >= THREE_D_SPAN_M) return { threeD: true, why: `anchors span ${span.toFixed(2)} m of height` };
  }
  const ref = zs.length ? zs.reduce((a, b) => a + b, 0) / zs.length : 0;
  for (const f of fixes) {
    if (!Number.isFinite(f.z) || !Number.isFinite(f.szz) || f.szz < 0) continue;
    const off = f.z - ref;
    if (Math.abs(off) >= THREE_D_SPAN_M && Math.sqrt(f.szz) < WELL_DETERMINED_SIGMA_M)
      return { threeD: true, why: `${f.tag} at ${f.z.toFixed(2)} m, ${Math.abs(off).toFixed(2)} m ${off > 0 ? 'above' : 'below'} ${zs.length ? 'the anchors' : 'z = 0 (no anchors known)'}` };
  }
  return { threeD: false, why: 'every anchor and fix at one height' };
}

// The side view's world box: x over the anchors and fixes, z over them with each fix's 1-sigma,
// plus a margin, and the floor (z = 0) always in view.
export function sideBox(anchors, fixes, { marginFrac = 0.1, minSpan = 1 } = {}) {
  const xs = [], zs = [0];
  for (const a of anchors) { if (Number.isFinite(a.x)) xs.push(a.x); if (Number.isFinite(a.z)) zs.push(a.z); }
  for (const f of fixes) {
    if (Number.isFinite(f.x)) xs.push(f.x);
    if (!Number.isFinite(f.z)) continue;
    const s = Number.isFinite(f.szz) && f.szz > 0 ? Math.sqrt(f.szz) : 0;
    zs.push(f.z - s, f.z + s);
  }
  const range = (v) => {
    let lo = v.length ? Math.min(...v) : 0, hi = v.length ? Math.max(...v) : minSpan;
    if (hi - lo < minSpan) { const mid = (lo + hi) / 2; lo = mid - minSpan / 2; hi = mid + minSpan / 2; }
    const m = (hi - lo) * marginFrac;
    return [lo - m, hi + m];
  };
  const [minX, maxX] = range(xs), [minZ, maxZ] = range(zs);
  return { minX, maxX, minZ, maxZ };
}
