// Unit tests of the dashboard's DOM-free modules (web/js), run by node directly: the geometry
// of the plan view, the fix state's ordering and bounds, the rate meter and the formatting.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { fitBox, makeTransform, niceStep, ticks, stepDigits, covarianceEllipse } from '../../web/js/plan_geometry.js';
import { FixState, parseFix, QUALITIES, TRAIL_WINDOW_S, MAX_TAGS, TRAIL_LOG_MAX } from '../../web/js/fix_state.js';
import { markerLook } from '../../web/js/plan_view.js';
import { FixBatcher } from '../../web/js/fix_batcher.js';
import { ecdf, histogram, binWidth, quantileSorted, allanLines, logAxis, linearAxis, cdfAt, cdfMarks, errorBins, symmetricRange } from '../../web/js/chart_math.js';
import { safePart, fileStamp, fixesCsvName, zoneEventsCsvName } from '../../web/js/download_name.js';
import { parseAllanCsv, parseAllanJson, parseCalibration, classifyImuFile } from '../../web/js/imu_files.js';
import { upperBound, lowerBound, stepTime } from '../../web/js/history_view_math.js';
import { RateMeter } from '../../web/js/rate_meter.js';
import * as fmt from '../../web/js/format.js';

const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b}`);

test('web.plan_geometry: transform keeps equal aspect, y up, and fits the box', () => {
  const box = { minX: 0, maxX: 2, minY: 0, maxY: 1 };
  const rect = { x: 10, y: 20, w: 400, h: 400 };
  const tf = makeTransform(box, rect);
  const [x0, y0] = tf.toPx(0, 0), [x1, y1] = tf.toPx(1, 1);
  close(x1 - x0, y0 - y1, 1e-9, 'one metre is the same number of pixels along x and y');
  assert.ok(y1 < y0, 'y grows upwards (canvas y grows downwards)');
  close(tf.scale, 200, 1e-9, 'the wider side (2 m) spans the 400 px');
  const [cx, cy] = tf.toPx(1, 0.5);
  close(cx, 210, 1e-9, 'box centre maps to rect centre (x)');
  close(cy, 220, 1e-9, 'box centre maps to rect centre (y)');
  close(tf.visible.maxY - tf.visible.minY, 2, 1e-9, 'the narrow axis shows more than the box');
});

test('web.plan_geometry: fitBox covers the points with a margin; default is the 1.2 m area', () => {
  const anchors = [{ x: 0, y: 0 }, { x: 1.2, y: 0 }, { x: 0, y: 1.2 }];
  const b = fitBox(anchors);
  assert.ok(b.minX < 0 && b.minY < 0 && b.maxX > 1.2 && b.maxY > 1.2, JSON.stringify(b));
  close(b.maxX - b.minX, b.maxY - b.minY, 1e-12, 'square area gives square box');
  assert.deepEqual(fitBox([]), fitBox(anchors), 'no anchors: the default 1.2 m area');
  const far = fitBox([{ x: -5, y: 3 }, { x: 5, y: 4 }]);
  assert.ok(far.minX < -5 && far.maxX > 5 && far.minY < 3 && far.maxY > 4);
});

test('web.plan_geometry: nice steps are 1, 2 or 5 x 10^k and ticks land on multiples', () => {
  for (const [span, px] of [[1.44, 500], [0.3, 800], [37, 300], [1000, 1200]]) {
    const step = niceStep(span, px);
    const mant = step / 10 ** Math.floor(Math.log10(step) + 1e-12);
    assert.ok([1, 2, 5].some((m) => Math.abs(mant - m) < 1e-9), `step ${step} for ${span} m over ${px} px`);
    const n = span / step;
    assert.ok(n >= 1 && n <= px / 70 * 2.5 + 1, `${n} ticks for ${span} m over ${px} px`);
  }
  const ts = ticks(-0.13, 1.33, 0.2);
  assert.deepEqual(ts.map((v) => v.toFixed(stepDigits(0.2))), ['0.0', '0.2', '0.4', '0.6', '0.8', '1.0', '1.2']);
  assert.equal(stepDigits(0.05), 2);
  assert.equal(stepDigits(5), 0);
});

test('web.plan_geometry: covariance ellipse matches a rotated diagonal covariance', () => {
  // Build C = R diag(a^2, b^2) R^T for known a, b, angle, and recover them.
  const a = 0.3, b = 0.1, th = 0.6;
  const c = Math.cos(th), s = Math.sin(th);
  const sxx = c * c * a * a + s * s * b * b, syy = s * s * a * a + c * c * b * b, sxy = c * s * (a * a - b * b);
  const e = covarianceEllipse(sxx, syy, sxy, 1);
  close(e.a, a, 1e-12, 'major semi-axis');
  close(e.b, b, 1e-12, 'minor semi-axis');
  close(e.angle, th, 1e-12, 'angle');
  const k = covarianceEllipse(sxx, syy, sxy, 2.4477);
  close(k.a, 2.4477 * a, 1e-12, 'scaled by k sigmas');
  assert.equal(covarianceEllipse(NaN, 1, 0, 1), null);
  assert.equal(covarianceEllipse(-1, 1, 0, 1), null);
});

const fix = (o) => parseFix({ type: 'fix', tag: 'T0', source: 'fused', run: 1, x: 0.5, y: 0.5, t: 0, ...o });

test('web.fix_state: parseFix rejects what is not a fix', () => {
  assert.equal(parseFix(null), null);
  assert.equal(parseFix({ tag: 'T0', source: 'imu', x: 0, y: 0, t: 0 }), null);
  assert.equal(parseFix({ tag: 'T0', source: 'uwb', x: '0', y: 0, t: 0 }), null);
  assert.equal(parseFix({ tag: '', source: 'uwb', x: 0, y: 0, t: 0 }), null);
  assert.equal(parseFix({ tag: 'T0', source: 'uwb', x: 0, y: Infinity, t: 0 }), null);
  const f = parseFix({ tag: 'T0', source: 'uwb', x: 1, y: 2, t: 3, ref_point: null, err: null });
  assert.equal(f.refPoint, null);
  assert.equal(f.err, null);
});

test('web.fix_state: parseFix keeps the quality; none reads as ok, an unknown one is no fix', () => {
  assert.deepEqual(QUALITIES, ['ok', 'degraded', 'reinit']);
  for (const q of QUALITIES) assert.equal(fix({ quality: q }).quality, q);
  assert.equal(fix({}).quality, 'ok', 'a server before the field sends none');
  for (const q of ['OK', 'bad', '', null, 1]) assert.equal(fix({ quality: q }), null, `quality ${JSON.stringify(q)}`);
});

test('web.plan_view: the marker look is the quality, unless the tag is stale', () => {
  for (const q of QUALITIES) {
    assert.equal(markerLook(fix({ quality: q }), false), q);
    assert.equal(markerLook(fix({ quality: q }), true), 'stale');
  }
  assert.equal(markerLook({ x: 0, y: 0 }, false), 'ok', 'a fix object without quality');
});

test('web.fix_state: within a connection only newer fixes are taken; a new connection resets', () => {
  const st = new FixState();
  st.newConnection();
  assert.ok(st.accept(fix({ t: 10, x: 0.1 })));
  assert.ok(!st.accept(fix({ t: 9, x: 0.2 })), 'an older fix (e.g. a late REST resync) is ignored');
  assert.ok(st.accept(fix({ t: 11, x: 0.3 })));
  assert.equal(st.tags.get('T0').fused.last.x, 0.3);
  assert.ok(!st.accept(fix({ t: 11, x: 0.3 })), 'a duplicate (snapshot + resync) is ignored');
  st.newConnection();
  assert.ok(st.accept(fix({ run: 2, t: 0.5, x: 0.9 })), 'after reconnect the server is authoritative');
  assert.equal(st.tags.get('T0').fused.trail.length, 1, 'a new run starts a new trail');
  assert.deepEqual(st.lastFixSnapshot(), { T0: { fused: { x: 0.9, y: 0.5, t: 0.5, run: 2 } } });
  assert.ok(Object.isFrozen(st.lastFixSnapshot().T0.fused), 'diagnostic snapshot is read-only');
});

test('web.fix_state: trails keep only the last window of the run clock, and are capped', () => {
  const st = new FixState();
  st.newConnection();
  for (let i = 0; i <= 100; i++) st.accept(fix({ t: i * 0.1, x: i * 0.01 }));
  const trail = st.tags.get('T0').fused.trail;
  const span = trail[trail.length - 1].t - trail[0].t;
  assert.ok(span <= TRAIL_WINDOW_S + 1e-9 && span > TRAIL_WINDOW_S - 0.1 - 1e-9, `trail spans ${span} s`);
  for (let i = 0; i < 5000; i++) st.accept(fix({ t: 20 + i * 1e-4, x: i * 1e-5 }));
  assert.ok(st.tags.get('T0').fused.trail.length <= 2000, 'trail length is bounded');
});

test('web.fix_state: the number of tags is bounded and overflow is counted', () => {
  const st = new FixState();
  st.newConnection();
  for (let i = 0; i < MAX_TAGS + 6; i++) st.accept(fix({ tag: `T${i}` }));
  assert.ok(MAX_TAGS >= 100, 'room for the 100 tags of the browser benchmark');
  assert.equal(st.tags.size, MAX_TAGS);
  assert.equal(st.droppedTags, 6);
});

test('web.rate_meter: counts per second over complete seconds', () => {
  let now = 10000; // ms
  const m = new RateMeter(() => now);
  for (let s = 0; s < 5; s++) {
    for (let i = 0; i < 50; i++) { m.tick(); now += 20; } // 50 messages per second
  }
  close(m.perSecond(), 50, 1e-9, 'steady 50 msg/s');
  now += 5000; // silence
  assert.equal(m.perSecond(), 0, 'falls to zero when messages stop');
});

test('web.format: every number carries its unit; unknown reads as a dash', () => {
  assert.equal(fmt.metres(0.9034), '0.903 m');
  assert.equal(fmt.cmFromMetres(0.14823), '14.82');
  assert.equal(fmt.cmWithUnit(0.1368), '13.68 cm');
  assert.equal(fmt.seconds(1.234), '1.2 s');
  assert.equal(fmt.rate(123.4), '123 msg/s');
  assert.equal(fmt.percentChange(0.1482, 0.1033), '-30.3 %');
  assert.equal(fmt.percent(0.125), '12.5 %');
  for (const f of [fmt.metres, fmt.cmFromMetres, fmt.seconds, fmt.rate, fmt.count, fmt.percent])
    assert.equal(f(undefined), fmt.DASH);
  assert.equal(fmt.metres(NaN), fmt.DASH);
});

test('web.fix_state: setTrailWindow cuts the trails to the new window at once', () => {
  const st = new FixState();
  st.newConnection();
  for (let i = 0; i <= 100; i++) st.accept(fix({ t: i * 0.1, x: i * 0.01 }));
  st.setTrailWindow(2);
  const trail = st.tags.get('T0').fused.trail;
  const span = trail[trail.length - 1].t - trail[0].t;
  assert.ok(span <= 2 + 1e-9 && span > 1.9 - 1e-9, `trail spans ${span} s after shortening to 2 s`);
  st.clear();
  assert.equal(st.tags.size, 0);
});

test('web.chart_math: empirical CDF, quantiles and histogram against hand counts', () => {
  assert.deepEqual(ecdf([3, 1, NaN, 2]), [[1, 1 / 3], [2, 2 / 3], [3, 1]]);
  const sorted = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];
  assert.equal(quantileSorted(sorted, 0.5), 5, 'median: smallest x with F >= 0.5');
  assert.equal(quantileSorted(sorted, 0.95), 10);
  assert.equal(quantileSorted(sorted, 0.1), 1);
  const h = histogram([0, 0.5, 1, 1.5, 2.9, 3], 1);
  assert.deepEqual(h.map((b) => b.count), [2, 2, 1, 1]);
  assert.deepEqual(h.map((b) => [b.lo, b.hi]), [[0, 1], [1, 2], [2, 3], [3, 4]]);
  const many = Array.from({ length: 1000 }, (_, i) => i * 0.037);
  const w = binWidth(Math.max(...many), 20);
  const hb = histogram(many, w);
  assert.equal(hb.reduce((a, b) => a + b.count, 0), 1000, 'every value in a bin');
  assert.ok(hb.length >= 10 && hb.length <= 40, `${hb.length} bins of ${w}`);
  assert.equal(histogram(many, 1e-9, 50).length, 50, 'bins are capped');
  const la = logAxis(0.013, 870);
  assert.deepEqual(la.ticks, [0.01, 0.1, 1, 10, 100, 1000].map((v, i) => 10 ** (i - 2)));
  const ax = linearAxis(0.3, 13.7, 400);
  assert.ok(ax.min <= 0.3 && ax.max >= 13.7 && ax.ticks.length >= 3);
});

test('web.chart_math: bins of each source\'s own errors, over [0, p99]', () => {
  // 0, 0.05, ..., 9.9 cm and two outliers (70, 80 cm) in place of the last two: p99 is the 198th
  // of 200 (index 197) = 9.85 cm; 9.85 / 20 = 0.49 -> width 0.5; bins up to 10 cm; the two
  // outliers are in the last bin, which then holds 9.5..9.85 (8 values) + 2.
  const v = Array.from({ length: 200 }, (_, i) => i * 0.05);
  v[198] = 70; v[199] = 80;
  const b = errorBins(v, 20);
  close(b.top, 9.85, 1e-12, 'p99');
  assert.equal(b.width, 0.5);
  assert.equal(b.bins.length, 20);
  close(b.bins.at(-1).hi, 10, 1e-12, 'last edge');
  assert.equal(b.overflow, 2);
  assert.equal(b.bins.at(-1).count, 10);
  assert.equal(b.bins.reduce((a, x) => a + x.count, 0), 200, 'every value in a bin');
  // A source with errors a tenth as large gets bins a tenth as wide, not one bar.
  const small = errorBins(v.map((x) => x / 10), 20);
  close(small.width, 0.05, 1e-12, 'width of the small errors');
  assert.equal(small.bins.length, 20);
  // Few values: p99 is the largest; 3.3 / 20 = 0.165 -> 0.2; bins to 3.4.
  const few = errorBins([0.4, 1.1, 3.3, NaN], 20);
  assert.equal(few.width, 0.2);
  assert.equal(few.bins.length, 17);
  assert.equal(few.overflow, 0);
  assert.deepEqual(errorBins([], 20).bins, []);
  assert.equal(errorBins([0, 0], 20).bins.length, 1, 'all zero: one bin');
});

test('web.chart_math: symmetric scatter range, CDF at a point and its quantile marks', () => {
  // 21.8 cm + 10 % = 23.98; a third of it is 7.99 -> step 10; up to the next 10: +-30.
  assert.deepEqual(symmetricRange(21.8), { min: -30, max: 30, step: 10 });
  assert.deepEqual(symmetricRange(2.7), { min: -3, max: 3, step: 1 });     // 2.97 -> step 1
  assert.deepEqual(symmetricRange(0), { min: -0.6, max: 0.6, step: 0.2 }); // at least 0.5 -> 0.6
  assert.deepEqual(symmetricRange(4.6), { min: -6, max: 6, step: 2 });     // 5.06 / 3 = 1.69 -> 2
  assert.deepEqual(symmetricRange(-4.6), symmetricRange(4.6), 'by magnitude');
  const s = [1, 2, 2, 3];
  assert.equal(cdfAt(s, 2), 0.75, 'share at or below');
  assert.equal(cdfAt(s, 0.5), 0);
  assert.equal(cdfAt(s, 2.5), 0.75);
  assert.equal(cdfAt(s, 3), 1);
  assert.ok(Number.isNaN(cdfAt([], 1)));
  // 0.1 .. 2.0 cm (20 values): the median is the 10th (1.0), the 95 % the 19th (1.9).
  const twenty = Array.from({ length: 20 }, (_, i) => Number(((i + 1) / 10).toFixed(1)));
  assert.deepEqual(cdfMarks(twenty), [{ q: 0.5, value: 1, text: 'median 1.0 cm' }, { q: 0.95, value: 1.9, text: '95 % 1.9 cm' }]);
  for (const m of cdfMarks(twenty)) assert.ok(cdfAt(twenty, m.value) >= m.q, 'a mark is where F reaches q');
  assert.deepEqual(cdfMarks([]), []);
});

test('web.download_name: named by run, tag, source and local time with its offset', () => {
  const t = Date.UTC(2026, 11, 24, 9, 15, 42);
  assert.equal(fileStamp(t, 60), '20261224T1015+0100');
  assert.equal(fileStamp(t, 0), '20261224T0915Z');
  assert.equal(fileStamp(Date.UTC(2026, 11, 24, 2, 5), -330), '20261223T2035-0530', 'west of UTC, the day before');
  assert.equal(fileStamp(t, 345), '20261224T1500+0545');
  const at = { offset: () => 60 };
  assert.equal(fixesCsvName({ run: '3', tag: 'T0', source: 'fused' }, { runStart: t, ...at }), 'uwbfuse-run3-T0-fused-20261224T1015+0100.csv');
  assert.equal(fixesCsvName({ run: '3' }, { runStart: t, ...at }), 'uwbfuse-run3-20261224T1015+0100.csv');
  assert.equal(fixesCsvName({ run: '3' }, at), 'uwbfuse-run3.csv', 'the run\'s start not known yet');
  assert.equal(fixesCsvName({ source: 'uwb', from: Date.UTC(2026, 11, 24, 9, 15), to: Date.UTC(2026, 11, 24, 10, 0) }, at),
    'uwbfuse-uwb-20261224T1015+0100-to-20261224T1100+0100.csv');
  assert.equal(fixesCsvName({ run: '3', from: Date.UTC(2026, 11, 24, 9, 20) }, { runStart: t, ...at }), 'uwbfuse-run3-20261224T1020+0100.csv', 'From wins over the run\'s start');
  assert.equal(fixesCsvName({ to: t }, at), 'uwbfuse-to-20261224T1015+0100.csv');
  assert.equal(fixesCsvName({}), 'uwbfuse.csv');
  assert.equal(safePart('../x y:z'), 'x_y_z', 'no separators, no leading dot');
  assert.equal(fixesCsvName({ tag: '///' }), 'uwbfuse-tag.csv');
  assert.equal(safePart('a'.repeat(100)).length, 40);
});

test('web.download_name: zone events named by zone and time', () => {
  const t = Date.UTC(2026, 11, 24, 9, 15, 42);
  const at = { offset: () => 60 };
  assert.equal(zoneEventsCsvName({ zone: 'dock', to: t }, at), 'uwbfuse-zone-events-dock-to-20261224T1015+0100.csv');
  assert.equal(zoneEventsCsvName({ to: t }, at), 'uwbfuse-zone-events-to-20261224T1015+0100.csv', 'every zone');
  assert.equal(zoneEventsCsvName({ zone: 'aisle:3', tag: 'T0', from: t, to: t + 3600e3 }, at),
    'uwbfuse-zone-events-aisle_3-T0-20261224T1015+0100-to-20261224T1115+0100.csv');
  assert.equal(zoneEventsCsvName({ zone: '..' }), 'uwbfuse-zone-events-zone.csv');
});

// An independent Allan deviation (non-overlapping, from its definition) of simulated noise with
// known parameters, compared with the IEEE 952 lines the chart draws.
function plainAdev(rates, fs, m) {
  const n = Math.floor(rates.length / m);
  const means = [];
  for (let k = 0; k < n; k++) { let s = 0; for (let i = 0; i < m; i++) s += rates[k * m + i]; means.push(s / m); }
  let acc = 0;
  for (let k = 1; k < n; k++) acc += (means[k] - means[k - 1]) ** 2;
  return Math.sqrt(acc / (2 * (n - 1)));
}
function gaussian(seed) {
  let s = seed >>> 0;
  const u = () => { s = (s * 1664525 + 1013904223) >>> 0; return (s + 0.5) / 4294967296; };
  return () => Math.sqrt(-2 * Math.log(u())) * Math.cos(2 * Math.PI * u());
}

test('web.chart_math: Allan lines match simulated white noise (N) and random walk (K)', () => {
  const fs = 100, n = 200000, g = gaussian(7);
  const N = 1e-3;                        // rad/s/sqrt(Hz) = rad/sqrt(s): white rate noise sd N*sqrt(fs)
  const white = Array.from({ length: n }, () => g() * N * Math.sqrt(fs));
  const [lineN] = allanLines({ angle_random_walk: N }, 0.1, 10, 1, 3);
  for (const [tau, sigma] of lineN.points) {
    const measured = plainAdev(white, fs, Math.round(tau * fs));
    assert.ok(Math.abs(measured / sigma - 1) < 0.1, `white noise at tau ${tau} s: ${measured} vs line ${sigma}`);
  }
  const K = 1e-4;                        // rate random walk: increments of sd K/sqrt(fs)
  let b = 0;
  const walk = Array.from({ length: n }, () => (b += g() * K / Math.sqrt(fs)));
  const [lineK] = allanLines({ rate_random_walk: K }, 10, 100, 1, 2);
  for (const [tau, sigma] of lineK.points) {
    const measured = plainAdev(walk, fs, Math.round(tau * fs));
    assert.ok(Math.abs(measured / sigma - 1) < 0.35, `random walk at tau ${tau} s: ${measured} vs line ${sigma}`);
  }
  const [lineB] = allanLines({ bias_instability: 1 }, 1, 10, 1, 2);
  close(lineB.points[0][1], 0.6643, 1e-4, 'flicker floor 0.664 B (IEEE 952)');
  const [q] = allanLines({ quantization: 2 }, 1, 4, 1, 2);
  close(q.points[1][1], Math.sqrt(3) * 2 / 4, 1e-12, 'quantization sqrt(3) Q / tau');
  const [r] = allanLines({ rate_ramp: 2 }, 1, 4, 180 / Math.PI, 2);
  close(r.points[1][1], (2 * 4 / Math.SQRT2) * 180 / Math.PI, 1e-9, 'rate ramp R tau / sqrt(2), scaled to deg');
});

test('web.imu_files: Allan CSV and JSON, calibration report, and clear errors', () => {
  const csv = parseAllanCsv('tau,adev_1,adev_2\n0.01,1e-3,2e-3\n0.02,7e-4,1.4e-3\n');
  assert.equal(csv.axes, 2);
  assert.deepEqual(csv.points[1], { tau: 0.02, adev: [7e-4, 1.4e-3] });
  assert.throws(() => parseAllanCsv('a,b\n1,2\n', 'x.csv'), /x\.csv: not an Allan curve/);
  assert.throws(() => parseAllanCsv('tau,adev_1\n1,abc\n', 'x.csv'), /x\.csv line 2/);
  const doc = { format: 'uwbfuse-allan/1', input: { sensor: 'gyro', units: 'deg/s' },
    axes: [{ axis: 1, si: { angle_random_walk_rad_per_sqrt_s: 6.4e-4, bias_instability_rad_per_s: null,
      quantization_rad: null, rate_ramp_rad_per_s2: null, rate_random_walk_rad_per_s_per_sqrt_s: 1.3e-5 },
    paper: { angle_random_walk_deg_per_sqrt_h: 2.2, rate_random_walk_deg_per_h_per_sqrt_h: 165.5 } }] };
  const a = parseAllanJson(doc);
  assert.equal(a.axes[0].si.angle_random_walk, 6.4e-4);
  assert.equal(a.axes[0].si.rate_random_walk, 1.3e-5);
  assert.equal(a.axes[0].si.bias_instability, null);
  assert.equal(a.axes[0].paper.rate_random_walk, 165.5);
  close(a.curveScale, 180 / Math.PI, 1e-12, 'deg/s input: lines scaled to deg');
  const acc = parseAllanJson({ format: 'uwbfuse-allan/1', input: { sensor: 'accel', units: 'm/s^2' },
    axes: [{ axis: 1, si: { velocity_random_walk_m_per_s_per_sqrt_s: 2e-3, accel_random_walk_m_per_s2_per_sqrt_s: 5e-5 } }] });
  assert.equal(acc.axes[0].si.angle_random_walk, 2e-3);
  assert.equal(acc.axes[0].si.rate_random_walk, 5e-5);
  assert.throws(() => parseAllanJson({ format: 'other' }, 'j.json'), /j\.json: not an Allan report/);
  const I = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const cal = parseCalibration({ acc: { T: I, K: I, B: [0, 0, 0] }, gyro: { T: I, K: I, B: [1, 2, 3] }, residuals: { acc_rms_m_s2: 0.01 } });
  assert.deepEqual(cal.gyro.B, [1, 2, 3]);
  assert.throws(() => parseCalibration({ acc: { T: [[1]], K: I, B: [0, 0, 0] }, gyro: { T: I, K: I, B: [0, 0, 0] }, residuals: {} }), /acc\.T: expected a 3x3/);
  assert.equal(classifyImuFile('c.json', JSON.stringify({ acc: { T: I, K: I, B: [0, 0, 0] }, gyro: { T: I, K: I, B: [0, 0, 0] }, residuals: {} })).kind, 'calibration');
  assert.throws(() => classifyImuFile('bad.json', '{nope'), /bad\.json: not valid JSON/);
});

test('web.history: upperBound finds the first fix after a time', () => {
  const f = [1, 2, 2, 3, 5].map((ts) => ({ ts }));
  assert.deepEqual([0, 1, 2, 2.5, 3, 4, 5, 6].map((t) => upperBound(f, t)), [0, 1, 3, 3, 4, 4, 5, 5]);
  assert.deepEqual([0, 1, 2, 2.5, 3, 4, 5, 6].map((t) => lowerBound(f, t)), [0, 0, 1, 3, 3, 4, 4, 5]);
});

test('web.history: a step back skips the fixes that share the shown time', () => {
  // Two fixes at ts 2 (a UWB and a fused fix of one range): with both shown, a step back shows
  // ts 1, not ts 2 again (the player stood still there).
  const f = [1, 2, 2, 3, 3, 3, 5].map((ts) => ({ ts }));
  const shownAt = (t) => upperBound(f, t);
  assert.equal(stepTime(f, shownAt(2), -1), 1);
  assert.equal(stepTime(f, shownAt(3), -1), 2);
  assert.equal(stepTime(f, shownAt(5), -1), 3);
  assert.equal(stepTime(f, shownAt(1), -1), 1, 'at the start it stays');
  assert.equal(stepTime(f, shownAt(1), 1), 2);
  assert.equal(stepTime(f, shownAt(2), 1), 3);
  assert.equal(stepTime(f, f.length, 1), 5, 'at the end it stays');
  assert.equal(stepTime([], 0, 1), null);
  // Walking back from the end visits every distinct time once.
  const seen = [];
  for (let t = 5; ;) { seen.push(t); const b = stepTime(f, shownAt(t), -1); if (b === t) break; t = b; }
  assert.deepEqual(seen, [5, 3, 2, 1]);
});

test('web.fix_state: every trail append is logged with the point before it; other changes bump the epoch', () => {
  const st = new FixState();
  st.newConnection();
  st.accept(fix({ t: 1, x: 0.1 }));
  st.accept(fix({ t: 2, x: 0.2 }));
  st.accept(fix({ t: 2, x: 0.2 })); // a duplicate: not taken, not logged
  st.accept(fix({ source: 'uwb', t: 2, x: 0.3 }));
  const log = st.drainTrailLog();
  assert.deepEqual(log.map((e) => [e.source, e.a && e.a.x, e.b.x]), [['fused', null, 0.1], ['fused', 0.1, 0.2], ['uwb', null, 0.3]]);
  assert.equal(st.drainTrailLog().length, 0, 'drained');
  assert.equal(st.lastT, 2);
  const e0 = st.trailEpoch;
  st.accept(fix({ run: 2, t: 0.5, x: 0.4 })); // a new run: the trail starts over
  assert.equal(st.trailEpoch, e0 + 1, 'a trail started over');
  st.setTrailWindow(3);
  assert.equal(st.trailEpoch, e0 + 2, 'the window changed');
  st.clear();
  assert.equal(st.trailEpoch, e0 + 3, 'cleared');
  assert.equal(st.lastT, null);
  for (let i = 0; i < TRAIL_LOG_MAX + 10; i++) st.accept(fix({ run: 3, t: i * 1e-3, x: i * 1e-6 }));
  assert.ok(st.trailLog.length <= TRAIL_LOG_MAX, 'the log is bounded when nobody drains it');
  assert.equal(st.trailEpoch, e0 + 4, 'an overflowing log counts as a change: drawings start over');
});

test('web.fix_batcher: every message counted once, fixes validated and kept in order, batches bounded', async () => {
  const batches = [];
  const b = new FixBatcher((x) => batches.push(x), { ms: 5, max: 3 });
  const msg = (o) => JSON.stringify({ type: 'fix', tag: 'T1', source: 'uwb', run: 1, x: 0.1, y: 0.2, t: 1, ...o });
  b.push(msg({ t: 1 }));
  b.push('{not json');
  b.push(JSON.stringify({ type: 'hello', version: 'x' }));
  b.push(msg({ x: 'far' }));        // a fix that is not valid
  b.push('null');
  b.push(msg({ t: 2 }));
  b.push(msg({ t: 3, source: 'fused' })); // the third fix: flushed at once (max 3)
  assert.equal(batches.length, 1, 'a full batch goes without waiting');
  b.push(msg({ t: 4 }));
  await new Promise((r) => setTimeout(r, 30));
  assert.equal(batches.length, 2, 'the rest goes after the timer');
  const all = batches.flatMap((x) => x.fixes);
  assert.deepEqual(all.map((f) => [f.t, f.source]), [[1, 'uwb'], [2, 'uwb'], [3, 'fused'], [4, 'uwb']]);
  assert.ok(all.every((f) => f.tag === 'T1' && f.x === 0.1 && f.y === 0.2), 'fields come through parseFix');
  const sum = (k) => batches.reduce((a, x) => a + x[k], 0);
  assert.equal(sum('messages'), 8);
  assert.equal(sum('bad'), 3, 'bad JSON, an invalid fix and a JSON null');
  assert.equal(sum('ignored'), 1, 'another message type');
  assert.equal(sum('messages'), all.length + sum('bad') + sum('ignored'), 'each message in exactly one count');
  b.flush();
  assert.equal(batches.length, 2, 'an empty flush sends nothing');
});

test('web.fix_batcher: a batched-stream frame (JSON array) counts each element as a message, in order', async () => {
  const batches = [];
  const b = new FixBatcher((x) => batches.push(x), { ms: 5, max: 100 });
  const fix = (o) => ({ type: 'fix', tag: 'T1', source: 'uwb', run: 1, x: 0.1, y: 0.2, t: 1, ...o });
  b.push(JSON.stringify([fix({ t: 1 }), fix({ t: 2, source: 'fused' }), { type: 'hello' }, fix({ x: 'far' }), null, [fix({ t: 9 })]]));
  b.push(JSON.stringify({ type: 'subscribed', tags: [], sources: [] })); // protocol messages stay objects
  b.push(JSON.stringify([fix({ t: 3 })]));
  b.push('[]');
  b.flush();
  const all = batches.flatMap((x) => x.fixes);
  assert.deepEqual(all.map((f) => [f.t, f.source]), [[1, 'uwb'], [2, 'fused'], [3, 'uwb']]);
  const sum = (k) => batches.reduce((a, x) => a + x[k], 0);
  assert.equal(sum('messages'), 9, 'six elements, an object, one element, an empty frame');
  assert.equal(sum('ignored'), 2, 'hello and subscribed');
  assert.equal(sum('bad'), 4, 'an invalid fix, a null, a nested array, an empty frame');
  assert.equal(sum('messages'), all.length + sum('bad') + sum('ignored'));
});
