// Draws the zones on a plan (an overlay of plan_view.js, under the fixes): each outline in its
// own colour with a faint fill and its name and occupant count, the zone selected for editing with
// a handle on each corner, and the outline being drawn in the editor (dashed, with its vertices)
// so far.

// Okabe-Ito colours the two sources do not use, then greys: a zone never looks like a fix.
const ZONE_COLORS = ['#CC79A7', '#009E73', '#D55E00', '#F0E442', '#56B4E9', '#999999'];
export const zoneColor = (i) => ZONE_COLORS[i % ZONE_COLORS.length];
const HANDLE_HALF = 5; // half the side of a corner handle, CSS px (zones_view.js grabs within 10)

function path(ctx, tf, pts, close) {
  ctx.beginPath();
  pts.forEach(([x, y], i) => {
    const [px, py] = tf.toPx(x, y);
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  if (close) ctx.closePath();
}

// `zones`: [{id, name, polygon}], `occupants(id)` -> tags, `draft`: [[x, y], ...] or null,
// `selected`: the id of the zone being edited, or null.
export function drawZones(ctx, tf, { zones, occupants, draft, selected = null }, colors, u = 1) {
  ctx.save();
  ctx.lineWidth = 2 * u;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  zones.forEach((z, i) => {
    if (!Array.isArray(z.polygon) || z.polygon.length < 3) return;
    const col = zoneColor(i);
    path(ctx, tf, z.polygon, true);
    ctx.globalAlpha = 0.12;
    ctx.fillStyle = col;
    ctx.fill();
    ctx.globalAlpha = 1;
    ctx.strokeStyle = col;
    ctx.stroke();
    const cx = z.polygon.reduce((s, p) => s + p[0], 0) / z.polygon.length;
    const cy = z.polygon.reduce((s, p) => s + p[1], 0) / z.polygon.length;
    const [px, py] = tf.toPx(cx, cy);
    const n = occupants(z.id).length;
    ctx.fillStyle = colors.text;
    ctx.fillText(`${z.name} (${n})`, px, py);
    if (z.id === selected) {
      const h = HANDLE_HALF * u;
      ctx.fillStyle = col;
      ctx.strokeStyle = colors.text;
      ctx.lineWidth = u;
      for (const [x, y] of z.polygon) {
        const [hx, hy] = tf.toPx(x, y);
        ctx.fillRect(hx - h, hy - h, 2 * h, 2 * h);
        ctx.strokeRect(hx - h, hy - h, 2 * h, 2 * h);
      }
      ctx.lineWidth = 2 * u;
    }
  });
  if (draft && draft.length) {
    ctx.setLineDash([6 * u, 4 * u]);
    ctx.strokeStyle = colors.text;
    path(ctx, tf, draft, false);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.fillStyle = colors.text;
    for (const [x, y] of draft) {
      const [px, py] = tf.toPx(x, y);
      ctx.beginPath();
      ctx.arc(px, py, 3.5 * u, 0, 2 * Math.PI);
      ctx.fill();
    }
  }
  ctx.restore();
}
