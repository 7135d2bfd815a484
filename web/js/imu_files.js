// Parsers for the files the IMU commands write (no DOM; tested under node):
//   uwbfuse allan --out-csv C --out-json J   C: "tau,adev_1[,adev_2,adev_3]"; J: format uwbfuse-allan/1
//   uwbfuse calibrate-imu --out-dir D        D/calibration.json (T, K, B per sensor, residuals)
// Each parser throws an Error whose message says what is wrong and what file was expected.

const GYRO_PREFIX = {
  quantization: 'quantization_', angle_random_walk: 'angle_random_walk_', bias_instability: 'bias_instability_',
  rate_random_walk: 'rate_random_walk_', rate_ramp: 'rate_ramp_',
};
const ACCEL_PREFIX = {
  quantization: 'quantization_', angle_random_walk: 'velocity_random_walk_', bias_instability: 'bias_instability_',
  rate_random_walk: 'accel_random_walk_', rate_ramp: 'accel_ramp_',
};

// The SI unit of each term, and the paper's units for gyros (docs/allan.md).
export const SI_UNITS = {
  gyro: { quantization: 'rad', angle_random_walk: 'rad/\u221as', bias_instability: 'rad/s', rate_random_walk: 'rad/s/\u221as', rate_ramp: 'rad/s\u00b2' },
  accel: { quantization: 'm/s', angle_random_walk: 'm/s/\u221as', bias_instability: 'm/s\u00b2', rate_random_walk: 'm/s\u00b2/\u221as', rate_ramp: 'm/s\u00b3' },
};
export const PAPER_KEYS = {
  quantization: ['quantization_deg', '\u00b0'],
  angle_random_walk: ['angle_random_walk_deg_per_sqrt_h', '\u00b0/\u221ah'],
  bias_instability: ['bias_instability_deg_per_h', '\u00b0/h'],
  rate_random_walk: ['rate_random_walk_deg_per_h_per_sqrt_h', '\u00b0/h/\u221ah'],
  rate_ramp: ['rate_ramp_deg_per_h2', '\u00b0/h\u00b2'],
};

const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);

// The Allan CSV: [{tau, adev: [a1, a2?, a3?]}], header "tau,adev_1,...".
export function parseAllanCsv(text, name = 'CSV') {
  const lines = text.split(/\r?\n/).filter((l) => l.trim() !== '');
  if (lines.length < 2 || !/^tau(,adev_\d)+$/.test(lines[0].trim())) {
    throw new Error(`${name}: not an Allan curve (expected the header "tau,adev_1,..." that uwbfuse allan --out-csv writes)`);
  }
  const axes = lines[0].split(',').length - 1;
  const points = [];
  for (let i = 1; i < lines.length; i++) {
    const cells = lines[i].split(',').map(Number);
    if (cells.length !== axes + 1 || !cells.every(Number.isFinite)) throw new Error(`${name} line ${i + 1}: expected ${axes + 1} numbers`);
    points.push({ tau: cells[0], adev: cells.slice(1) });
  }
  return { axes, points };
}

// The Allan JSON: sensor, units, the SI terms per axis in canonical keys, paper terms (gyro).
export function parseAllanJson(doc, name = 'JSON') {
  if (!doc || doc.format !== 'uwbfuse-allan/1') throw new Error(`${name}: not an Allan report (expected "format": "uwbfuse-allan/1" from uwbfuse allan --out-json)`);
  const sensor = doc.input && doc.input.sensor === 'accel' ? 'accel' : 'gyro';
  const prefixes = sensor === 'accel' ? ACCEL_PREFIX : GYRO_PREFIX;
  const axes = (doc.axes || []).map((a) => {
    const si = {};
    for (const [key, prefix] of Object.entries(prefixes)) {
      const k = Object.keys(a.si || {}).find((x) => x.startsWith(prefix));
      si[key] = k ? num(a.si[k]) : null;
    }
    const paper = {};
    if (a.paper) for (const [key, [k]] of Object.entries(PAPER_KEYS)) paper[key] = num(a.paper[k]);
    return { axis: a.axis, si, paper: a.paper ? paper : null, regions: a.regions || {} };
  });
  const units = (doc.input && doc.input.units) || (sensor === 'accel' ? 'm/s^2' : 'rad/s');
  // The curve is in the input units; the terms are SI. deg/s input: lines are scaled back to deg.
  const curveScale = units === 'deg/s' ? 180 / Math.PI : 1;
  return { sensor, units, curveScale, axes, input: doc.input || {} };
}

function matrix3(m, what) {
  if (!Array.isArray(m) || m.length !== 3 || !m.every((r) => Array.isArray(r) && r.length === 3 && r.every((v) => num(v) !== null))) {
    throw new Error(`${what}: expected a 3x3 matrix of numbers`);
  }
  return m;
}

// calibration.json of calibrate-imu: {acc: {T, K, B}, gyro: {T, K, B}, residuals, ...}.
export function parseCalibration(doc, name = 'calibration.json') {
  if (!doc || !doc.acc || !doc.gyro || !doc.residuals) {
    throw new Error(`${name}: not a calibration report (expected calibration.json from uwbfuse calibrate-imu --out-dir)`);
  }
  const triad = (t, what) => ({
    T: matrix3(t.T, `${name} ${what}.T`), K: matrix3(t.K, `${name} ${what}.K`),
    B: Array.isArray(t.B) && t.B.length === 3 && t.B.every((v) => num(v) !== null) ? t.B : (() => { throw new Error(`${name} ${what}.B: expected 3 numbers`); })(),
    units: t.units || {},
  });
  return { acc: triad(doc.acc, 'acc'), gyro: triad(doc.gyro, 'gyro'), residuals: doc.residuals,
    intervals: Array.isArray(doc.static_intervals) ? doc.static_intervals : [], detector: doc.detector || {},
    iterations: doc.iterations || {}, method: doc.method || '' };
}

// Decides what a loaded file is from its content: {kind: 'allan-csv'|'allan-json'|'calibration', data}.
export function classifyImuFile(name, text) {
  const trimmed = text.trimStart();
  if (trimmed.startsWith('{')) {
    let doc;
    try { doc = JSON.parse(text); } catch (e) { throw new Error(`${name}: not valid JSON (${e.message})`); }
    if (doc && doc.format === 'uwbfuse-allan/1') return { kind: 'allan-json', data: parseAllanJson(doc, name) };
    return { kind: 'calibration', data: parseCalibration(doc, name) };
  }
  return { kind: 'allan-csv', data: parseAllanCsv(text, name) };
}
