// The side view (x–z) under the plan, for 3D sites (side_view_math.js heightVerdict): anchors
// and each tag's latest fixes by height, every fix with a bar of ±1 sigma of z (from its szz)
// and the same marker look as on the plan (marker_paint.js), so quality reads alike. The axes
// have their own scales (a strip: heights are small beside a hall's length), each labelled in m.
// Redrawn in requestAnimationFrame, at most REDRAW_HZ times a second.

import { niceStep, ticks, stepDigits } from './plan_geometry.js';
import { SOURCES } from './fix_state.js';
import { markerLook, STALE_AFTER_S } from './plan_view.js';
import { paintMarker } from './marker_paint.js';
import { heightVerdict, sideBox } from './side_view_math.js';

const REDRAW_HZ = 10; // a glance at height: a tenth of a second late is still live
const PAD = { left: 52, right: 12, top: 10, bottom: 36 }; // CSS px at u = 1

function cssVar(style, name, fallback) {
  return style.getPropertyValue(name).trim() || fallback;
}

export class SideView {
  constructor(canvas, fixState, { box = canvas.parentElement, now = () => Date.now() } = {}) {
    this.canvas = canvas;
    this.box = box;          // hidden while the site is flat
    this.state = fixState;
    this.now = now;
    this.anchors = [];
    this.verdict = { threeD: false, why: 'no data yet' };
    this.markers = [];       // of the last frame, for tests
    this.range = null;
    this.pending = false;
    this.lastDraw = 0;
    this.drawnVersion = -1;
    this.colors = null;
    new ResizeObserver(() => this.invalidate(true)).observe(box);
  }

  setGeometry({ anchors }) {
    if (anchors) this.anchors = anchors;
    this.invalidate(true);
  }

  invalidate(force = false) {
    if (force) this.drawnVersion = -1;
    if (this.pending) return;
    this.pending = true;
    const frame = (t) => {
      if (this.drawnVersion !== -1 && t - this.lastDraw < 1000 / REDRAW_HZ - 4) { requestAnimationFrame(frame); return; }
      this.pending = false;
      if (this.drawnVersion === this.state.version) return;
      this.drawnVersion = this.state.version;
      this.lastDraw = t;
      this.#draw();
    };
    requestAnimationFrame(frame);
  }

  #latestFixes() {
    const out = [];
    for (const [tag, entry] of this.state.tags) {
      for (const s of SOURCES) {
        const tr = entry[s];
        if (!tr) continue;
        const stale = (this.now() - tr.receivedAt) / 1000 > STALE_AFTER_S;
        out.push({ tag, source: s, fix: tr.last, stale });
      }
    }
    return out;
  }

  #draw() {
    const shown = this.#latestFixes();
    const fixes = shown.map((m) => ({ ...m.fix, tag: m.tag }));
    // Once 3D, a site stays so until its anchors change: a tag stepping down must not hide the view.
    if (!this.verdict.threeD || this.verdictAnchors !== this.anchors) {
      this.verdict = heightVerdict(this.anchors, fixes);
      this.verdictAnchors = this.anchors;
    }
    const show = this.verdict.threeD;
    if (this.box.hidden === show) this.box.hidden = !show;
    this.box.dataset.why = this.verdict.why;
    if (!show) { this.markers = []; return; }

    const u = Math.min(1.6, Math.max(0.8, (parseFloat(getComputedStyle(document.documentElement).fontSize) || 16) / 16));
    const rectBox = this.canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, Math.floor(rectBox.width)), H = Math.max(1, Math.floor(rectBox.height));
    if (this.canvas.width !== Math.round(W * dpr) || this.canvas.height !== Math.round(H * dpr)) {
      this.canvas.width = Math.round(W * dpr);
      this.canvas.height = Math.round(H * dpr);
    }
    if (!this.colors) {
      const s = getComputedStyle(document.documentElement);
      this.colors = {
        bg: cssVar(s, '--plan-bg', '#fff'), grid: cssVar(s, '--plan-grid', '#e5e7eb'), axis: cssVar(s, '--plan-axis', '#475569'),
        text: cssVar(s, '--plan-text', '#1f2937'), anchor: cssVar(s, '--c-anchor', '#111827'),
        uwb: cssVar(s, '--c-uwb', '#d55e00'), fused: cssVar(s, '--c-fused', '#0072b2'),
      };
    }
    const c = this.colors;
    const g = this.canvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = c.bg;
    g.fillRect(0, 0, W, H);
    const rect = { x: PAD.left * u, y: PAD.top * u, w: W - (PAD.left + PAD.right) * u, h: H - (PAD.top + PAD.bottom) * u };
    if (rect.w < 40 || rect.h < 20) return;
    const b = sideBox(this.anchors, fixes);
    this.range = b;
    const sx = rect.w / (b.maxX - b.minX), sz = rect.h / (b.maxZ - b.minZ);
    const toPx = (x, z) => [rect.x + (x - b.minX) * sx, rect.y + rect.h - (z - b.minZ) * sz];

    // Grid and labels.
    const font = (px, w = 400) => `${w} ${Math.max(10, Math.round(px * u))}px system-ui, sans-serif`;
    g.lineWidth = 1;
    g.font = font(11);
    g.fillStyle = c.text;
    const xStep = niceStep(b.maxX - b.minX, rect.w), zStep = niceStep(b.maxZ - b.minZ, rect.h, 30);
    g.textAlign = 'center'; g.textBaseline = 'top';
    for (const x of ticks(b.minX, b.maxX, xStep)) {
      const [px] = toPx(x, 0);
      g.strokeStyle = Math.abs(x) < 1e-9 ? c.axis : c.grid;
      g.beginPath(); g.moveTo(Math.round(px) + 0.5, rect.y); g.lineTo(Math.round(px) + 0.5, rect.y + rect.h); g.stroke();
      g.fillText(x.toFixed(stepDigits(xStep)), px, rect.y + rect.h + 4 * u);
    }
    g.textAlign = 'right'; g.textBaseline = 'middle';
    for (const z of ticks(b.minZ, b.maxZ, zStep)) {
      const [, py] = toPx(0, z);
      g.strokeStyle = Math.abs(z) < 1e-9 ? c.axis : c.grid;
      g.beginPath(); g.moveTo(rect.x, Math.round(py) + 0.5); g.lineTo(rect.x + rect.w, Math.round(py) + 0.5); g.stroke();
      g.fillText(z.toFixed(stepDigits(zStep)), rect.x - 5 * u, py);
    }
    g.font = font(11, 600);
    g.textAlign = 'center'; g.textBaseline = 'bottom';
    g.fillText('x (m)', rect.x + rect.w / 2, H - 2 * u);
    g.save();
    g.translate(12 * u, rect.y + rect.h / 2);
    g.rotate(-Math.PI / 2);
    g.textBaseline = 'middle';
    g.fillText('z (m)', 0, 0);
    g.restore();

    g.save();
    g.beginPath(); g.rect(rect.x, rect.y, rect.w, rect.h); g.clip();
    for (const a of this.anchors) {
      if (!Number.isFinite(a.x) || !Number.isFinite(a.z)) continue;
      const [px, py] = toPx(a.x, a.z);
      g.beginPath();
      g.moveTo(px, py - 7 * u); g.lineTo(px + 6 * u, py + 5 * u); g.lineTo(px - 6 * u, py + 5 * u);
      g.closePath();
      g.fillStyle = c.anchor;
      g.fill();
    }
    const drawn = [];
    for (const { tag, source, fix, stale } of shown) {
      if (!Number.isFinite(fix.z)) continue;
      const [px, py] = toPx(fix.x, fix.z);
      const sigma = Number.isFinite(fix.szz) && fix.szz >= 0 ? Math.sqrt(fix.szz) : null;
      if (sigma !== null) {
        // ±1 sigma of z as a bar with end caps.
        const top = toPx(fix.x, fix.z + sigma)[1], bottom = toPx(fix.x, fix.z - sigma)[1];
        g.strokeStyle = c[source];
        g.lineWidth = 1.5;
        g.beginPath();
        g.moveTo(px, top); g.lineTo(px, bottom);
        g.moveTo(px - 4 * u, top); g.lineTo(px + 4 * u, top);
        g.moveTo(px - 4 * u, bottom); g.lineTo(px + 4 * u, bottom);
        g.stroke();
      }
      const look = markerLook(fix, stale);
      g.save();
      g.translate(px, py);
      paintMarker(g, source, look, 6 * u, u, c[source], c.bg);
      g.restore();
      drawn.push({ tag, source, look, x: fix.x, z: fix.z, sigmaZ: sigma, px, py });
    }
    g.restore();
    this.markers = drawn;
  }

  // For tests and the console.
  snapshot() {
    return { shown: !this.box.hidden, why: this.verdict.why, markers: this.markers.map((m) => ({ ...m })), range: this.range && { ...this.range } };
  }
}
