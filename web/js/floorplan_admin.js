// Administration of the floor plan: upload the image (PUT /api/v1/floorplan, the file's bytes as
// they are), edit its placement (PUT /api/v1/floorplan/placement), and the two-point scale
// calibration: click two points of the image whose distance is known, type that distance in m
// (and, if wanted, where point 1 lies on the plan and the plan direction from 1 to 2), and the
// placement follows (floorplan_geometry.js calibrate). Outcomes on the panel's status line.

import { ActionReport } from './action_report.js';
import { requestJson, storedToken } from './api.js';
import { calibrate } from './floorplan_geometry.js';
import { fixed } from './format.js';

const UPLOAD_TIMEOUT_MS = 60000; // 20 MiB over a slow link
const MAX_BYTES = 20 * 1024 * 1024;
const TYPES = ['image/png', 'image/jpeg', 'image/svg+xml'];

export class FloorplanAdmin {
  // el: {file, upload, originX, originY, mpp, rotation, savePlacement, calib, calibPoints,
  //      distance, at1x, at1y, direction, compute, clearPoints, status}
  constructor(el, layer, { onChanged = () => {} } = {}) {
    this.el = el;
    this.layer = layer;
    this.onChanged = onChanged;
    this.points = []; // image pixels {u, v} clicked, at most two
    this.fit = null;  // how the image sits in the calibration canvas: {k, ox, oy}
    this.actions = new ActionReport(el.status);
    this.log = this.actions.log;
    el.upload.addEventListener('click', () => this.upload());
    el.savePlacement.addEventListener('click', () => this.savePlacement());
    el.compute.addEventListener('click', () => this.compute());
    el.clearPoints.addEventListener('click', () => { this.points = []; this.#drawCalib(); });
    el.calib.addEventListener('click', (ev) => this.#pick(ev));
    new ResizeObserver(() => this.#drawCalib()).observe(el.calib);
  }

  // After the layer (re)loaded: the placement fields and the calibration picture.
  refresh() {
    const p = this.layer.placement;
    if (!this.el.savePlacement.closest('div').contains(document.activeElement)) {
      this.el.originX.value = String(p.origin.x);
      this.el.originY.value = String(p.origin.y);
      this.el.mpp.value = String(p.metres_per_pixel);
      this.el.rotation.value = String(p.rotation_deg);
    }
    // Clicked points belong to the image they were clicked on: a reconnect keeps them, a new image not.
    if (this.layer.etag !== this.pointsEtag) { this.points = []; this.pointsEtag = this.layer.etag; }
    this.#drawCalib();
  }

  async upload() {
    const file = this.el.file.files[0];
    if (!file) { this.actions.refuse('Upload floor plan', 'choose a PNG, JPEG or SVG file first'); return; }
    // Refused here only what the server would refuse anyway, to spare a 20 MiB round trip; the
    // server checks the bytes themselves.
    if (file.size > MAX_BYTES) { this.actions.refuse('Upload floor plan', `${file.name} is ${fixed(file.size / 1048576, 1)} MiB; at most 20 MiB`); return; }
    if (!TYPES.includes(file.type)) { this.actions.refuse('Upload floor plan', `${file.name} is ${file.type || 'of an unknown type'}; choose a PNG, JPEG or SVG file`); return; }
    let r;
    try {
      r = await requestJson('PUT', '/api/v1/floorplan', { blob: file, token: storedToken(), timeoutMs: UPLOAD_TIMEOUT_MS });
    } catch (e) {
      this.actions.report('Upload floor plan', false, e.message, e.status);
      return;
    }
    this.actions.report('Upload floor plan', true, `${file.name} stored (${r.media_type}, ${fixed(r.bytes / 1024, 1)} KiB)`);
    this.onChanged();
  }

  #placementFromFields() {
    const n = (input) => (input.value.trim() === '' ? NaN : Number(input.value));
    return { origin: { x: n(this.el.originX), y: n(this.el.originY) }, metres_per_pixel: n(this.el.mpp), rotation_deg: n(this.el.rotation) };
  }

  async savePlacement() {
    const p = this.#placementFromFields();
    const missing = [['origin x (m)', p.origin.x], ['origin y (m)', p.origin.y], ['scale (m/px)', p.metres_per_pixel], ['rotation (°)', p.rotation_deg]]
      .filter(([, v]) => !Number.isFinite(v)).map(([k]) => k);
    if (missing.length) { this.actions.refuse('Save placement', `fill in ${missing.join(', ')}; nothing was saved`); return; }
    let r;
    try {
      r = await requestJson('PUT', '/api/v1/floorplan/placement', { body: p, token: storedToken(), timeoutMs: 8000 });
    } catch (e) {
      this.actions.report('Save placement', false, e.message, e.status);
      return;
    }
    this.actions.report('Save placement', true,
      `origin (${fixed(r.origin.x, 3)}, ${fixed(r.origin.y, 3)}) m, ${r.metres_per_pixel.toPrecision(4)} m/px, ${fixed(r.rotation_deg, 1)}°`);
    this.onChanged();
  }

  // The two-point calibration into the placement fields (Save placement stores them).
  compute() {
    if (this.points.length < 2) { this.actions.refuse('Calibrate', 'click two points of the image first'); return; }
    const opt = (input) => (input.value.trim() === '' ? null : Number(input.value));
    const x = opt(this.el.at1x), y = opt(this.el.at1y);
    if ((x === null) !== (y === null)) { this.actions.refuse('Calibrate', 'give both x and y (m) of point 1, or neither'); return; }
    const res = calibrate({
      p1: this.points[0], p2: this.points[1], distanceM: opt(this.el.distance) ?? NaN,
      at1: x === null ? null : { x, y }, directionDeg: opt(this.el.direction), current: this.#currentOrLayer(),
    });
    if (res.error) { this.actions.refuse('Calibrate', res.error); return; }
    const p = res.placement;
    this.el.originX.value = String(+p.origin.x.toFixed(4));
    this.el.originY.value = String(+p.origin.y.toFixed(4));
    this.el.mpp.value = String(+p.metres_per_pixel.toPrecision(6));
    this.el.rotation.value = String(+p.rotation_deg.toFixed(3));
    const px = Math.hypot(this.points[1].u - this.points[0].u, this.points[1].v - this.points[0].v);
    this.actions.report('Calibrate', true,
      `${fixed(px, 1)} px = ${opt(this.el.distance)} m: ${p.metres_per_pixel.toPrecision(4)} m/px; press Save placement to store it`);
  }

  #currentOrLayer() {
    const p = this.#placementFromFields();
    return [p.origin.x, p.origin.y, p.metres_per_pixel, p.rotation_deg].every(Number.isFinite) ? p : this.layer.placement;
  }

  #pick(ev) {
    if (!this.fit) return;
    const r = this.el.calib.getBoundingClientRect();
    const u = (ev.clientX - r.left - this.fit.ox) / this.fit.k, v = (ev.clientY - r.top - this.fit.oy) / this.fit.k;
    if (u < 0 || v < 0 || u > this.layer.width || v > this.layer.height) return;
    if (this.points.length >= 2) this.points = [];
    this.points.push({ u, v });
    this.#drawCalib();
  }

  #drawCalib() {
    const cv = this.el.calib;
    const box = cv.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, Math.floor(box.width)), H = Math.max(1, Math.floor(box.height));
    cv.width = Math.round(W * dpr); cv.height = Math.round(H * dpr);
    const g = cv.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, W, H);
    const text = this.points.map((p, i) => `${i + 1}: (${fixed(p.u, 1)}, ${fixed(p.v, 1)}) px`).join(', ');
    this.el.calibPoints.textContent = this.layer.image
      ? (text || 'click point 1 on the image')
      : 'upload a floor plan to calibrate it';
    if (!this.layer.image) { this.fit = null; return; }
    const k = Math.min(W / this.layer.width, H / this.layer.height);
    this.fit = { k, ox: (W - this.layer.width * k) / 2, oy: (H - this.layer.height * k) / 2 };
    g.drawImage(this.layer.image, this.fit.ox, this.fit.oy, this.layer.width * k, this.layer.height * k);
    const at = (p) => [this.fit.ox + p.u * k, this.fit.oy + p.v * k];
    g.lineWidth = 2;
    g.strokeStyle = '#d55e00';
    g.fillStyle = '#d55e00';
    g.font = '600 12px system-ui, sans-serif';
    if (this.points.length === 2) {
      g.beginPath(); g.moveTo(...at(this.points[0])); g.lineTo(...at(this.points[1])); g.stroke();
    }
    this.points.forEach((p, i) => {
      const [x, y] = at(p);
      g.beginPath(); g.arc(x, y, 5, 0, 2 * Math.PI); g.stroke();
      g.fillText(String(i + 1), x + 7, y - 7);
    });
  }

  snapshot() { return { points: this.points.map((p) => ({ ...p })), fit: this.fit && { ...this.fit } }; }
}
