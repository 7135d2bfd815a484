// DOM-free floor plan and height modules under node: the pixel <-> plan mapping, the two-point
// calibration, the canvas transform, when the side view shows, its box, and the z ± sigma text.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { imageToPlan, planToImage, calibrate, imageCanvasTransform, imageCorners, normaliseDeg, DEFAULT_PLACEMENT } from '../../web/js/floorplan_geometry.js';
import { makeTransform } from '../../web/js/plan_geometry.js';
import { heightVerdict, sideBox, THREE_D_SPAN_M } from '../../web/js/side_view_math.js';
import { heightWithSigma } from '../../web/js/format.js';

const close = (a, b, eps = 1e-9, what = '') => assert.ok(Math.abs(a - b) <= eps, `${what} ${a} != ${b}`);

test('floorplan: pixels map onto the plan with y up and back', () => {
  const p = { origin: { x: 2, y: 10 }, metres_per_pixel: 0.05, rotation_deg: 0 };
  assert.deepEqual(imageToPlan(p, 0, 0), [2, 10], 'pixel (0, 0) is the origin');
  const [x, y] = imageToPlan(p, 100, 40);
  close(x, 7); close(y, 8, 1e-9, 'v down is y down by 40 px * 0.05 m');
  for (const rot of [0, 30, -90, 135]) {
    const q = { ...p, rotation_deg: rot };
    const [px, py] = imageToPlan(q, 123.4, 56.7);
    const [u, v] = planToImage(q, px, py);
    close(u, 123.4, 1e-9, `u at ${rot}°`); close(v, 56.7, 1e-9, `v at ${rot}°`);
  }
  // 90° counter-clockwise: the image's x axis points along the plan's +y.
  const [rx, ry] = imageToPlan({ ...p, rotation_deg: 90 }, 10, 0);
  close(rx, 2); close(ry, 10.5);
  const corners = imageCorners(p, 200, 100);
  assert.deepEqual(corners.map(([a, b]) => [+a.toFixed(9), +b.toFixed(9)]), [[2, 10], [12, 10], [12, 5], [2, 5]]);
});

test('floorplan: the two-point calibration gives the scale, and with more the rotation and origin', () => {
  // 300 px apart on the image, 6 m apart in reality: 0.02 m/px.
  const p1 = { u: 100, v: 200 }, p2 = { u: 280, v: 440 };
  const r = calibrate({ p1, p2, distanceM: 6 });
  assert.ok(!r.error, r.error);
  close(r.placement.metres_per_pixel, 6 / 300);
  assert.equal(r.placement.rotation_deg, DEFAULT_PLACEMENT.rotation_deg, 'the rotation is kept without a direction');
  assert.deepEqual(r.placement.origin, DEFAULT_PLACEMENT.origin, 'the origin is kept without point 1');

  // Point 1 at (1, 2) m, and 1 -> 2 along the plan's +x: both points land where they should.
  const full = calibrate({ p1, p2, distanceM: 6, at1: { x: 1, y: 2 }, directionDeg: 0 }).placement;
  const [x1, y1] = imageToPlan(full, p1.u, p1.v), [x2, y2] = imageToPlan(full, p2.u, p2.v);
  close(x1, 1, 1e-9, 'x1'); close(y1, 2, 1e-9, 'y1');
  close(x2, 7, 1e-9, 'x2'); close(y2, 2, 1e-9, 'y2');
  // The image line 1 -> 2 points down-right (-53.13° in plan orientation), so the image turns by +53.13°.
  close(full.rotation_deg, (Math.atan2(240, 180) * 180) / Math.PI, 1e-9, 'rotation');

  assert.match(calibrate({ p1, p2: p1, distanceM: 6 }).error, /at least 1 pixel/);
  assert.match(calibrate({ p1, p2, distanceM: 0 }).error, /distance/);
  assert.match(calibrate({ p1, p2, distanceM: NaN }).error, /distance/);
  assert.match(calibrate({ p1, p2, distanceM: 1, at1: { x: NaN, y: 0 } }).error, /point 1/);
  assert.equal(normaliseDeg(190), -170);
  assert.equal(normaliseDeg(-180), 180);
});

test('floorplan: the canvas transform puts image pixels where imageToPlan says', () => {
  const p = { origin: { x: -1, y: 3 }, metres_per_pixel: 0.01, rotation_deg: 25 };
  const tf = makeTransform({ minX: -2, maxX: 4, minY: -1, maxY: 5 }, { x: 50, y: 10, w: 600, h: 600 });
  const dpr = 2;
  const [a, b, c, d, e, f] = imageCanvasTransform(p, tf.toPx, dpr);
  for (const [u, v] of [[0, 0], [300, 0], [0, 200], [123, 456]]) {
    const dev = [a * u + c * v + e, b * u + d * v + f];
    const [px, py] = tf.toPx(...imageToPlan(p, u, v));
    close(dev[0], px * dpr, 1e-6, 'device x'); close(dev[1], py * dpr, 1e-6, 'device y');
  }
});

test('side view: shown for anchors spanning height or a well-determined tag off their level', () => {
  const flat = [{ x: 0, y: 0, z: 0.3 }, { x: 1.2, y: 0, z: 0.3 }, { x: 0, y: 1.2, z: 0.3 }];
  assert.equal(heightVerdict(flat, [{ tag: 'T0', z: 0.31, szz: 1e-4 }]).threeD, false);
  const tall = [...flat, { x: 1.2, y: 1.2, z: 0.3 + THREE_D_SPAN_M }];
  const v = heightVerdict(tall, []);
  assert.equal(v.threeD, true);
  assert.match(v.why, /anchors span 0\.50 m/);
  const up = heightVerdict(flat, [{ tag: 'T1', z: 1.5, szz: 0.01 }]);
  assert.equal(up.threeD, true);
  assert.match(up.why, /T1 at 1\.50 m, 1\.20 m above/);
  assert.equal(heightVerdict([], [{ tag: 'T1', z: 1.5, szz: 0.01 }]).why, 'T1 at 1.50 m, 1.50 m above z = 0 (no anchors known)');
  // A z far off but with a 1-sigma of 1 m says nothing about height.
  assert.equal(heightVerdict(flat, [{ tag: 'T1', z: 1.5, szz: 1 }]).threeD, false);
  assert.equal(heightVerdict(flat, [{ tag: 'T1', z: 1.5, szz: null }]).threeD, false);
});

test('side view: the box holds every anchor, fix and ±1 sigma bar, and the floor', () => {
  const b = sideBox([{ x: 0, z: 2.5 }, { x: 10, z: 2.5 }], [{ x: 4, z: 1.2, szz: 0.04 }]);
  assert.ok(b.minX < 0 && b.maxX > 10);
  assert.ok(b.minZ < 0, 'z = 0 in view');
  assert.ok(b.maxZ > 2.5);
  const low = sideBox([], [{ x: 1, z: -0.5, szz: 0.25 }]);
  assert.ok(low.minZ < -1, 'the bar below the fix (z - sigma = -1 m) is in view');
});

test('format: z with its 1-sigma in m', () => {
  assert.equal(heightWithSigma(1.25, 1.44e-4), '1.250 ± 0.012 m');
  assert.equal(heightWithSigma(1.25, null), '1.250 m');
  assert.equal(heightWithSigma(null, 1e-4), '\u2013');
});
