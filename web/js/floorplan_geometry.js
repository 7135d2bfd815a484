// Floor plan geometry, DOM-free (tested under node): where an image pixel lies on the plan, and
// the two-point scale calibration. A placement is the API's (docs/api.md, "Floor plan"):
// {origin: {x, y} (m, the image's top-left corner), metres_per_pixel (m/px), rotation_deg
// (counter-clockwise)}. Image pixels (u, v) have v down, the plan has y up, so a pixel maps to
// origin + metres_per_pixel * R(rotation) * (u, -v).

export const DEFAULT_PLACEMENT = Object.freeze({ origin: { x: 0, y: 0 }, metres_per_pixel: 0.01, rotation_deg: 0 });

const RAD = Math.PI / 180;

export function imageToPlan(p, u, v) {
  const s = p.metres_per_pixel, th = p.rotation_deg * RAD;
  const c = Math.cos(th), sn = Math.sin(th);
  return [p.origin.x + s * (c * u + sn * v), p.origin.y + s * (sn * u - c * v)];
}

export function planToImage(p, x, y) {
  const s = p.metres_per_pixel, th = p.rotation_deg * RAD;
  const c = Math.cos(th), sn = Math.sin(th);
  const dx = (x - p.origin.x) / s, dy = (y - p.origin.y) / s;
  // The inverse of the rotation, then v's sign back.
  return [c * dx + sn * dy, sn * dx - c * dy];
}

// The plan positions of the image's four corners (m), clockwise from the top-left.
export function imageCorners(p, width, height) {
  return [[0, 0], [width, 0], [width, height], [0, height]].map(([u, v]) => imageToPlan(p, u, v));
}

// The two-point calibration. p1, p2: image pixels {u, v} the user clicked; distanceM: their real
// distance (m). Optional: at1 {x, y}, the plan position (m) of p1 (places the origin), and
// directionDeg, the plan direction from p1 to p2 (degrees counter-clockwise from x; sets the
// rotation). What is not given is kept from `current`. Returns {placement} or {error} in words.
export function calibrate({ p1, p2, distanceM, at1 = null, directionDeg = null, current = DEFAULT_PLACEMENT }) {
  const du = p2.u - p1.u, dv = p2.v - p1.v;
  const px = Math.hypot(du, dv);
  if (!(px >= 1)) return { error: 'the two points must be at least 1 pixel apart' };
  if (!(Number.isFinite(distanceM) && distanceM > 0)) return { error: 'the distance must be a number of metres > 0' };
  let rotation = current.rotation_deg;
  if (directionDeg !== null) {
    if (!Number.isFinite(directionDeg)) return { error: 'the direction must be a number of degrees' };
    // The image direction of p1 -> p2 in plan orientation (v down becomes y up).
    const imageDeg = Math.atan2(-dv, du) / RAD;
    rotation = normaliseDeg(directionDeg - imageDeg);
  }
  const placement = { origin: { ...current.origin }, metres_per_pixel: distanceM / px, rotation_deg: rotation };
  if (at1 !== null) {
    if (!Number.isFinite(at1.x) || !Number.isFinite(at1.y)) return { error: 'the position of point 1 must be x and y in metres' };
    // With the origin at 0, p1 lands at q; shifting by at1 - q puts it at at1.
    const [qx, qy] = imageToPlan({ ...placement, origin: { x: 0, y: 0 } }, p1.u, p1.v);
    placement.origin = { x: at1.x - qx, y: at1.y - qy };
  }
  return { placement };
}

// Degrees into (-180, 180].
export function normaliseDeg(d) {
  const r = ((d % 360) + 360) % 360;
  return r > 180 ? r - 360 : r;
}

// The 2-D canvas transform (a, b, c, d, e, f) drawing image pixels onto the plan, for a
// world->CSS-pixel mapping toPx (plan_geometry.js makeTransform), times the device pixel ratio.
export function imageCanvasTransform(p, toPx, dpr = 1) {
  const [x0, y0] = toPx(...imageToPlan(p, 0, 0));
  const [x1, y1] = toPx(...imageToPlan(p, 1, 0));
  const [x2, y2] = toPx(...imageToPlan(p, 0, 1));
  return [(x1 - x0) * dpr, (y1 - y0) * dpr, (x2 - x0) * dpr, (y2 - y0) * dpr, x0 * dpr, y0 * dpr];
}
