// How a fix's marker looks, painted at (0, 0) on a 2-D context: the plan view caches these as
// sprites, the side view (side_view.js) paints them in place, so both show a fix's quality alike.
// UWB-only: a diamond; EKF fused: a disc, in the source colour. The look (plan_view.js markerLook):
//   ok        filled, with a halo;
//   degraded  a pale fill hatched with diagonal lines and a solid outline: the fix is there but
//             wide (its covariance, not its point, is the answer);
//   reinit    hollow with a second, outer ring: a track that just (re)started;
//   stale     hollow and dashed.
// r: the radius (CSS px); u: the page's size unit (hatch spacing, ring gap).
export function paintMarker(g, kind, look, r, u, colour, halo) {
  const shape = (rr) => {
    g.beginPath();
    if (kind === 'uwb') {
      g.moveTo(0, -rr); g.lineTo(rr, 0); g.lineTo(0, rr); g.lineTo(-rr, 0);
      g.closePath();
    } else {
      g.arc(0, 0, rr, 0, 2 * Math.PI);
    }
  };
  shape(r);
  if (look === 'stale') {
    g.lineWidth = 2;
    g.strokeStyle = colour;
    g.setLineDash([3, 2]);
    g.stroke();
    g.setLineDash([]);
    return;
  }
  if (look === 'reinit') {
    g.lineWidth = 2;
    g.strokeStyle = colour;
    g.stroke();
    shape(r + 3 * u);
    g.lineWidth = 1;
    g.stroke();
    return;
  }
  if (look === 'degraded') {
    g.save();
    g.clip();
    g.globalAlpha = 0.3;
    g.fillStyle = colour;
    g.fillRect(-r, -r, 2 * r, 2 * r);
    g.globalAlpha = 1;
    g.beginPath();
    const gap = 3.5 * u; // px between hatch lines
    for (let d = -2 * r; d <= 2 * r; d += gap) { g.moveTo(d - r, r); g.lineTo(d + r, -r); }
    g.lineWidth = 1.2;
    g.strokeStyle = colour;
    g.stroke();
    g.restore();
    shape(r);
    g.lineWidth = 1.5;
    g.strokeStyle = colour;
    g.stroke();
    return;
  }
  g.fillStyle = colour;
  g.fill();
  g.lineWidth = kind === 'uwb' ? 1.5 : 2;
  g.strokeStyle = halo;
  g.stroke();
}
