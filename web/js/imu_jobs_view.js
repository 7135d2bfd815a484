// IMU tools run on the server: the raw recordings are uploaded (POST /api/v1/imu/calibration or
// /allan, admin), the job's progress is polled (GET /api/v1/imu/jobs/{id}) into a progress bar
// with its stage, and the result is handed to the IMU view, which draws it as it draws the CLI's
// files. Refusals are reported with the HTTP status and what to do (action_report.js).

import { ActionReport } from './action_report.js';
import { getJson, requestJson } from './api.js';

const POLL_MS = 250;
// Uploading and parsing 64 MiB on a busy 2-core machine takes seconds, not the usual 8 s bound.
const UPLOAD_TIMEOUT_MS = 120000;
// The server's default --max-upload-bytes: the whole JSON body (the files and a few fields).
export const UPLOAD_LIMIT_BYTES = 64 * 1024 * 1024;

const pct = (f) => `${Math.round(100 * f)} %`;

export class ImuJobsView {
  constructor(el, { onResult }) {
    this.el = el;
    this.onResult = onResult;
    this.report = new ActionReport(el.status);
    this.job = null; // the last status polled, for tests
    this.polls = 0;
    this.progressSeen = []; // every progress value shown for the current job (tests: the bar moved)
    el.calibForm.addEventListener('submit', (ev) => { ev.preventDefault(); this.#runCalibration(); });
    el.allanForm.addEventListener('submit', (ev) => { ev.preventDefault(); this.#runAllan(); });
  }

  get log() { return this.report.log; }

  async #runCalibration() {
    const acc = this.el.acc.files[0], gyro = this.el.gyro.files[0];
    if (!acc || !gyro) return this.report.refuse('Run calibration', 'choose the accelerometer and the gyroscope file');
    const body = { acc: await acc.text(), gyro: await gyro.text(), acc_name: acc.name, gyro_name: gyro.name };
    const initStatic = this.el.initStatic.value.trim();
    if (initStatic !== '') body.init_static_s = Number(initStatic);
    await this.#start('Run calibration', '/api/v1/imu/calibration', body, acc.size + gyro.size);
  }

  async #runAllan() {
    const rates = this.el.rates.files[0];
    if (!rates) return this.report.refuse('Run Allan analysis', 'choose the file of rates');
    const body = { rates: await rates.text(), name: rates.name, sensor: this.el.sensor.value, taus: this.el.taus.value };
    if (body.sensor === 'gyro') body.units = this.el.units.value;
    const rate = this.el.rate.value.trim();
    if (rate !== '') body.rate_hz = Number(rate);
    await this.#start('Run Allan analysis', '/api/v1/imu/allan', body, rates.size);
  }

  async #start(action, path, body, bytes) {
    if (bytes > UPLOAD_LIMIT_BYTES) {
      return this.report.refuse(action, `the files are ${Math.round(bytes / 1048576)} MiB, more than the server takes ` +
        `(${UPLOAD_LIMIT_BYTES / 1048576} MiB together); cut the recording or raise --max-upload-bytes`);
    }
    this.progressSeen = [];
    this.#show({ state: 'uploading', stage: `uploading ${(bytes / 1048576).toFixed(1)} MiB`, progress: 0 });
    let r;
    try {
      r = await requestJson('POST', path, { body, timeoutMs: UPLOAD_TIMEOUT_MS });
    } catch (e) {
      this.#show(null);
      return this.report.report(action, false, e.message, e.status);
    }
    this.report.report(action, true, `job ${r.id} started (${r.inputs ? Object.values(r.inputs).slice(0, 2).join(', ') : r.kind})`);
    this.#follow(action, r);
  }

  async #follow(action, status) {
    this.#show(status);
    while (status.state === 'queued' || status.state === 'running') {
      await new Promise((res) => setTimeout(res, POLL_MS));
      try {
        status = await getJson(`/api/v1/imu/jobs/${status.id}`);
        this.polls += 1;
      } catch (e) {
        this.report.report(action, false, e.message, e.status);
        return;
      }
      this.#show(status);
    }
    if (status.state === 'failed') return this.report.report(action, false, `job ${status.id} failed: ${status.error}`, 0);
    try {
      this.onResult(status.kind, status.result);
      const warn = status.warnings && status.warnings.length ? ` Warning: ${status.warnings.join(' ')}` : '';
      this.report.report(action, true, `job ${status.id} done in ${status.elapsed_s.toFixed(1)} s; the result is shown below.${warn}`);
    } catch (e) {
      this.report.report(action, false, `job ${status.id}: the result could not be shown: ${e.message}`, 0);
    }
  }

  #show(status) {
    this.job = status;
    const p = this.el.progress;
    p.value = status ? status.progress : 0;
    if (status) this.progressSeen.push(status.progress);
    p.dataset.state = status ? status.state : 'idle';
    this.el.text.textContent = status ? `${status.state}: ${status.stage} (${pct(status.progress)})` : '';
  }

  snapshot() { return { job: this.job, polls: this.polls, progressSeen: this.progressSeen.slice(), log: this.log.slice() }; }
}
