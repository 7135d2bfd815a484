// IMU tools: files from the user's disk (read in the browser) or a server job's result shown as the Allan deviation on log-log
// axes with the fitted IEEE 952 lines and the five terms in the paper's units, and the multi-position
// calibration (T, K, B per sensor) with its residuals.

import { classifyImuFile, parseAllanCsv, parseAllanJson, parseCalibration, SI_UNITS, PAPER_KEYS } from './imu_files.js';
import { allanLines, ALLAN_TERMS } from './chart_math.js';
import { drawChart, chartColors } from './chart.js';
import { count } from './format.js';

const TERM_NAME = {
  quantization: 'Quantization', angle_random_walk: 'Angle random walk', bias_instability: 'Bias instability',
  rate_random_walk: 'Rate random walk', rate_ramp: 'Rate ramp',
};
const ACCEL_NAME = { ...TERM_NAME, angle_random_walk: 'Velocity random walk', rate_random_walk: 'Accel. random walk', rate_ramp: 'Accel. ramp' };

// Significant digits, plain or exponent, without trailing noise.
function sig(v, digits = 4) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '\u2013';
  const a = Math.abs(v);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? v.toExponential(digits - 1) : String(Number(v.toPrecision(digits)));
}

function el(tag, text, attrs = {}) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = text;
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
}

export class ImuView {
  constructor({ input, status, allanCanvas, allanTable, allanInfo, calibBox }) {
    this.el = { input, status, allanCanvas, allanTable, allanInfo, calibBox };
    this.curve = null;
    this.report = null;
    this.calib = null;
    input.addEventListener('change', () => this.loadFiles([...input.files]));
    new ResizeObserver(() => this.#drawAllan()).observe(allanCanvas);
  }

  async loadFiles(files) {
    const done = [], errors = [];
    for (const f of files) {
      try { // a failed render must not leave the status saying nothing
        if (f.size > 64 * 1024 * 1024) throw new Error(`${f.name}: ${Math.round(f.size / 1048576)} MiB is too large for an Allan or calibration file (at most 64 MiB)`);
        const { kind, data } = classifyImuFile(f.name, await f.text());
        if (kind === 'allan-csv') this.curve = data;
        else if (kind === 'allan-json') this.report = data;
        else this.calib = data;
        done.push(`${f.name} (${kind})`);
      } catch (e) {
        errors.push(e.message);
      }
    }
    const parts = [];
    if (done.length) parts.push(`Loaded ${done.join(', ')}.`);
    if (errors.length) parts.push(errors.join(' '));
    if (this.report && !this.curve) parts.push('Add the Allan CSV (--out-csv) to see the curve.');
    if (this.curve && !this.report) parts.push('Add the Allan JSON (--out-json) to see the fitted terms.');
    this.el.status.textContent = parts.join(' ');
    this.el.status.classList.toggle('warn', errors.length > 0);
    try {
      this.#drawAllan();
      this.#renderTerms();
      this.#renderCalibration();
    } catch (e) {
      this.el.status.textContent += ` Could not show the files: ${e.message}`;
      this.el.status.classList.add('warn');
      throw e;
    }
  }

  // A finished server job (imu_jobs_view.js): the same documents the CLI writes, drawn the same way.
  showServerResult(kind, result) {
    if (kind === 'allan') {
      this.curve = parseAllanCsv(result.csv, 'the job\u2019s curve');
      this.report = parseAllanJson(result.report, 'the job\u2019s report');
    } else {
      this.calib = parseCalibration(result.report, 'the job\u2019s report');
    }
    this.#drawAllan();
    this.#renderTerms();
    this.#renderCalibration();
  }

  #drawAllan() {
    const c = chartColors();
    const colors = [c.fused, c.uwb, c.accent];
    const series = [];
    const units = this.report ? this.report.units : 'input units';
    if (this.curve) {
      const taus = this.curve.points.map((p) => p.tau);
      for (let a = 0; a < this.curve.axes; a++) {
        series.push({ kind: 'line', color: colors[a], width: 2, points: this.curve.points.map((p) => [p.tau, p.adev[a]]) });
      }
      if (this.report) {
        const lo = Math.min(...taus), hi = Math.max(...taus);
        this.report.axes.forEach((ax, a) => {
          for (const line of allanLines(ax.si, lo, hi, this.report.curveScale)) {
            series.push({ kind: 'line', color: colors[a % 3], width: 1.2, dash: [5, 4], alpha: 0.85, points: line.points });
          }
        });
      }
    }
    this.allanDrawn = drawChart(this.el.allanCanvas, {
      x: { label: '\u03c4 (s)', log: true }, y: { label: `Allan deviation \u03c3(\u03c4) (${units})`, log: true },
      empty: 'load the Allan CSV and JSON written by uwbfuse allan', series,
    });
    this.el.allanCanvas.dataset.series = String(series.length);
  }

  #renderTerms() {
    const box = this.el.allanTable;
    box.replaceChildren();
    const r = this.report;
    if (!r) return;
    const gyro = r.sensor === 'gyro';
    const table = el('table', undefined, { class: 'data', id: 'allan-terms' });
    const head = el('tr');
    head.append(el('th', 'Term', { scope: 'col' }), el('th', 'Unit', { scope: 'col' }));
    for (const ax of r.axes) head.append(el('th', `axis ${ax.axis}`, { scope: 'col', class: 'num' }));
    const thead = el('thead');
    thead.append(head);
    table.append(thead);
    const body = el('tbody');
    for (const term of ALLAN_TERMS) {
      const tr = el('tr', undefined, { 'data-term': term.key });
      tr.append(el('th', `${(gyro ? TERM_NAME : ACCEL_NAME)[term.key]} ${term.symbol}`, { scope: 'row' }));
      tr.append(el('td', gyro ? PAPER_KEYS[term.key][1] : SI_UNITS.accel[term.key]));
      for (const ax of r.axes) {
        const v = gyro ? ax.paper && ax.paper[term.key] : ax.si[term.key];
        tr.append(el('td', sig(v), { class: 'num', 'data-axis': String(ax.axis) }));
      }
      body.append(tr);
    }
    table.append(body);
    box.append(table);
    const i = r.input;
    this.el.allanInfo.textContent = `${gyro ? 'Gyroscope' : 'Accelerometer'}: ${i.samples ?? '\u2013'} samples at ${sig(i.sample_rate_hz)} Hz ` +
      `(${sig(i.duration_s)} s), input in ${r.units}; terms ${gyro ? 'in the paper\u2019s units (\u00b0, h)' : 'in SI units'}; ` +
      '\u2013 where the curve has no region of that slope. Dashed: the fitted lines (IEEE 952).';
  }

  #renderCalibration() {
    const box = this.el.calibBox;
    box.replaceChildren();
    const k = this.calib;
    if (!k) return;
    const matrix = (title, m, unit, id) => {
      const fig = el('figure', undefined, { class: 'matrix' });
      fig.append(el('figcaption', `${title}${unit ? ` (${unit})` : ''}`));
      const t = el('table', undefined, { class: 'data', id });
      const tb = el('tbody');
      for (const row of Array.isArray(m[0]) ? m : [m]) {
        const tr = el('tr');
        for (const v of row) tr.append(el('td', sig(v, 6), { class: 'num' }));
        tb.append(tr);
      }
      t.append(tb);
      fig.append(t);
      return fig;
    };
    for (const [name, tri, label] of [['acc', k.acc, 'Accelerometer'], ['gyro', k.gyro, 'Gyroscope']]) {
      const sec = el('div', undefined, { class: 'calib-sensor', 'data-sensor': name });
      sec.append(el('h4', label));
      const row = el('div', undefined, { class: 'matrices' });
      row.append(matrix('T misalignment', tri.T, tri.units.T, `calib-${name}-T`),
        matrix('K scale', tri.K, tri.units.K, `calib-${name}-K`),
        matrix('B bias', tri.B, tri.units.B, `calib-${name}-B`));
      sec.append(row);
      box.append(sec);
    }
    const res = k.residuals;
    const dl = el('dl', undefined, { class: 'kv', id: 'calib-residuals' });
    const item = (label, value) => { dl.append(el('dt', label), el('dd', value)); };
    item('accelerometer RMS of |a| \u2212 g', `${sig(res.acc_rms_m_s2)} m/s\u00b2 over ${count(res.acc_residual_count)} samples in ${count(k.intervals.length)} static intervals`);
    item('gyroscope RMS gravity-direction error', `${sig(res.gyro_rms_angle_deg)}\u00b0 (max ${sig(res.gyro_max_angle_deg)}\u00b0) over ${res.gyro_rotations ?? '\u2013'} rotations`);
    item('static intervals used', String(k.intervals.length));
    if (k.detector.chosen_k !== undefined) item('detector threshold factor k', String(k.detector.chosen_k));
    if (k.iterations.acc !== undefined) item('solver iterations (acc, gyro)', `${k.iterations.acc} (${k.iterations.acc_stop}), ${k.iterations.gyro} (${k.iterations.gyro_stop})`);
    box.append(el('h4', 'Residuals'), dl, el('p', k.method, { class: 'small muted' }));
  }

  snapshot() {
    return { curvePoints: this.curve ? this.curve.points.length : 0, axes: this.report ? this.report.axes : null,
      calib: this.calib ? { acc: this.calib.acc, gyro: this.calib.gyro, residuals: this.calib.residuals } : null };
  }
}
