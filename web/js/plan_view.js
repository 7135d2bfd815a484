// The plan view: a to-scale map of the area on a <canvas>, drawn by hand.
// Axes in metres with a grid, equal aspect ratio, y up, auto-fitted to the anchors and reference
// points. Sharp on high-DPI screens (the backing store is devicePixelRatio times the CSS size).
// Redraws happen in requestAnimationFrame and only when something changed (invalidate()).
// Zoom and pan: mouse wheel (about the pointer), drag, two fingers, or the keyboard on the focused
// canvas (+ / - zoom, arrow keys pan, 0 resets to the auto-fit). The plans sit in a long page, so
// the wheel only zooms with Ctrl/⌘ held or once the plan was clicked (until the pointer leaves it,
// it loses focus or Escape); otherwise it scrolls the page and a hint on the plan says how to zoom.
// On touch screens one finger scrolls the page (touch-action: pan-y, style.css) and two fingers
// pan and pinch-zoom the plan. Hovering over a marker reports the
// fix through onHover (the page shows it in a readout box). A tag whose last fix is older than
// staleAfterS seconds (by ageOf: the page's one age clock, server_clock.js) is drawn hollow and labelled "stale"; a fix
// the estimator marks degraded or reinit has a look of its own (markerLook, #markerSprite).

import { fitBox, makeTransform, niceStep, ticks, stepDigits, covarianceEllipse } from './plan_geometry.js';
import { SOURCES } from './fix_state.js';
import { TrailLayer } from './trail_layer.js';
import { SpriteCache, blit } from './plan_sprites.js';
import { paintMarker } from './marker_paint.js';

const PAD = { left: 56, right: 16, top: 16, bottom: 44 }; // CSS px around the plot at u = 1, for labels
const K95_2D = Math.sqrt(5.991); // 95 % of a 2-D Gaussian lies within this many sigmas
const ZOOM_MIN = 0.25, ZOOM_MAX = 200; // relative to the auto-fit
const KEY_ZOOM = 1.25, KEY_PAN = 0.1;  // per key press: factor, fraction of the visible span
const SPRITE_ELLIPSE_MAX_PX = 120;      // CSS px: larger ellipses are drawn as paths, not cached
const HOVER_PX = 14;                   // CSS px: how close the pointer must be to a marker
const HINT_MS = 1500;                  // how long the zoom hint stays after an ignored wheel
export const STALE_AFTER_S = 3;
// Live data redraws the plan at most this often: fixes come at 10 Hz per tag, so twice that shows
// every fix (at most 50 ms late), and each redraw also costs the compositor a frame; a 60 Hz
// redraw would triple the CPU time without showing more. Interaction is redrawn at once.
const DATA_REDRAW_HZ = 20;

// How a marker is drawn: 'stale' (no fix for staleAfterS: the position is old, whatever its
// quality), else the fix's quality: 'ok', 'degraded' or 'reinit' (fix_state.js QUALITIES).
export function markerLook(fix, stale) {
  return stale ? 'stale' : fix.quality ?? 'ok';
}

function cssVar(style, name, fallback) {
  const v = style.getPropertyValue(name).trim();
  return v || fallback;
}

export class PlanView {
  constructor(canvas, fixState, { onHover = () => {}, onDraw = () => {}, staleAfterS = STALE_AFTER_S, now = () => Date.now(), ageOf = null } = {}) {
    this.onHover = onHover;
    this.onDraw = onDraw; // after each redraw, with its performance.now() (the first-paint benchmark)
    this.ageOf = ageOf; // track -> s since its last fix was made; null: since it arrived
    this.staleAfterS = staleAfterS;
    this.now = now;
    this.view = { zoom: 1, cx: null, cy: null }; // null centre: the auto-fit centre
    this.tf = null;     // the last drawn world->pixel transform, for hit tests
    this.hover = null;  // {x, y} CSS px of the pointer over the canvas, or null
    this.drawStats = { count: 0, totalMs: 0, maxMs: 0 }; // for the browser benchmarks
    this.staticCanvas = null; this.staticKey = null;    // cached grid, anchors and points
    this.trails = new TrailLayer();                       // trails drawn incrementally
    this.sprites = new SpriteCache();                     // markers and ellipses as bitmaps
    this.geometryVersion = 0; this.colorsVersion = 0;
    this.lastDrawEnd = 0; this.drawMsAvg = 0;            // frame budget, see invalidate()
    this.lastDrawFrame = -Infinity;
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.state = fixState;
    this.anchors = [];
    this.refPoints = [];
    this.layers = { uwb: true, fused: true, trails: true, ellipse: true };
    this.overlays = []; // draw(ctx, tf, colors, u) each frame, under the fixes (zone_layer.js)
    this.grabbers = []; // see addGrabber()
    this.stale = false; // no live connection: positions are the last known, drawn faded
    this.held = false;  // see hold()
    this.lastShown = []; // the markers of the last frame ({tag, f, u, stale}), for drawnMarkers()
    this.drawnVersion = -1;
    this.pending = false;
    this.cssW = 0; this.cssH = 0; this.dpr = 1;
    this.colors = null;
    this.u = 1; // size unit: the page's root font size / 16 px, so text and markers grow on wall screens

    new ResizeObserver(() => this.#resize()).observe(canvas.parentElement);
    // devicePixelRatio changes (browser zoom, moving to another screen) do not resize the box.
    const watchDpr = () => {
      const mq = matchMedia(`(resolution: ${window.devicePixelRatio}dppx)`);
      mq.addEventListener('change', () => { this.#resize(); watchDpr(); }, { once: true });
    };
    watchDpr();
    matchMedia('(prefers-color-scheme: dark)').addEventListener('change', () => {
      this.colors = null;
      this.invalidate(true);
    });
    this.wheelZooms = false; // armed by a click on the plan: the wheel zooms instead of scrolling
    this.hint = this.#makeHint();
    this.#bindInput();
    this.#resize();
  }

  // The "how to zoom" hint over the plan (CSS shows it on hover and after an ignored wheel). It
  // repeats what the text under the plan says, so it is hidden from screen readers.
  #makeHint() {
    const hint = document.createElement('div');
    hint.className = 'plan-hint';
    if (this.canvas.id) hint.id = `${this.canvas.id}-hint`;
    hint.setAttribute('aria-hidden', 'true');
    const platform = navigator.userAgentData?.platform || navigator.platform || '';
    this.hintIdle = `${/mac|iphone|ipad/i.test(platform) ? '⌘' : 'Ctrl'} + wheel or click to zoom`;
    hint.textContent = this.hintIdle;
    this.canvas.after(hint);
    return hint;
  }

  #setWheelZooms(on) {
    if (on === this.wheelZooms) return;
    this.wheelZooms = on;
    this.hint.textContent = on ? 'wheel zooms · Esc to scroll' : this.hintIdle;
  }

  #flashHint() {
    this.hint.classList.add('flash');
    clearTimeout(this.hintTimer);
    this.hintTimer = setTimeout(() => this.hint.classList.remove('flash'), HINT_MS);
  }

  // ---- zoom and pan --------------------------------------------------------------------------
  get zoom() { return this.view.zoom; }

  resetView() {
    this.view = { zoom: 1, cx: null, cy: null };
    this.invalidate(true);
  }

  // Zooms by `factor` keeping the world point under CSS pixel (px, py) where it is.
  zoomAt(factor, px, py) {
    if (!this.tf) return;
    const z = Math.min(ZOOM_MAX, Math.max(ZOOM_MIN, this.view.zoom * factor));
    const f = z / this.view.zoom;
    if (f === 1) return;
    const [wx, wy] = this.tf.toWorld(px, py);
    const { cx, cy } = this.tf.centre;
    // The centre moves towards the fixed point by (1 - 1/f) of the distance.
    this.view = { zoom: z, cx: wx + (cx - wx) / f, cy: wy + (cy - wy) / f };
    this.invalidate(true);
  }

  // Pans by (dx, dy) CSS pixels (content follows the pointer).
  panBy(dx, dy) {
    if (!this.tf) return;
    const { cx, cy } = this.tf.centre;
    this.view = { ...this.view, cx: cx - dx / this.tf.scale, cy: cy + dy / this.tf.scale };
    this.invalidate(true);
  }

  #bindInput() {
    const cv = this.canvas;
    const local = (ev) => { const r = cv.getBoundingClientRect(); return [ev.clientX - r.left, ev.clientY - r.top]; };
    cv.addEventListener('wheel', (ev) => {
      // A wheel passing over the plan on its way down the page must scroll the page. (A trackpad
      // pinch arrives as a wheel with ctrlKey, so it zooms.)
      if (!this.wheelZooms && !ev.ctrlKey && !ev.metaKey) { this.#flashHint(); return; }
      ev.preventDefault();
      const [x, y] = local(ev);
      this.zoomAt(Math.exp(-ev.deltaY * 0.0015), x, y);
    }, { passive: false });
    let drag = null;
    cv.addEventListener('pointerdown', (ev) => {
      // One finger belongs to the page (it scrolls); touch pans and zooms with two, below.
      if (ev.button !== 0 || ev.pointerType === 'touch') return;
      this.#setWheelZooms(true);
      // An overlay may take the press (a zone's corner being moved); otherwise it pans.
      const [x, y] = local(ev);
      const grab = this.grabbers.reduce((g, grabber) => g || grabber(x, y), null);
      drag = { x: ev.clientX, y: ev.clientY, id: ev.pointerId, grab };
      cv.setPointerCapture(ev.pointerId);
      cv.classList.add('dragging');
    });
    cv.addEventListener('pointermove', (ev) => {
      if (drag && ev.pointerId === drag.id) {
        if (drag.grab) drag.grab.move(...local(ev));
        else this.panBy(ev.clientX - drag.x, ev.clientY - drag.y);
        drag.x = ev.clientX; drag.y = ev.clientY;
      }
      const [x, y] = local(ev);
      this.hover = { x, y };
      this.#reportHover();
    });
    const end = (ev) => {
      if (drag && ev.pointerId === drag.id) {
        if (drag.grab) drag.grab.end();
        drag = null;
        cv.classList.remove('dragging');
      }
    };
    cv.addEventListener('pointerup', end);
    cv.addEventListener('pointercancel', end);
    cv.addEventListener('pointerleave', () => {
      this.hover = null; this.onHover(null);
      if (!drag) this.#setWheelZooms(false);
    });
    cv.addEventListener('blur', () => this.#setWheelZooms(false));
    // Two fingers: pan by the move of their midpoint, zoom by the change of their distance. Their
    // touchmove is cancelled so the page neither scrolls nor zooms; once the browser scrolls (one
    // finger went first) the events can no longer be cancelled and the plan leaves them alone.
    let pinch = null;
    const pair = (ev) => {
      const r = cv.getBoundingClientRect();
      const [a, b] = ev.touches;
      return { d: Math.hypot(a.clientX - b.clientX, a.clientY - b.clientY),
        x: (a.clientX + b.clientX) / 2 - r.left, y: (a.clientY + b.clientY) / 2 - r.top };
    };
    cv.addEventListener('touchstart', (ev) => { pinch = ev.touches.length === 2 ? pair(ev) : null; }, { passive: true });
    cv.addEventListener('touchmove', (ev) => {
      if (!pinch || ev.touches.length !== 2 || !ev.cancelable) return;
      ev.preventDefault();
      const p = pair(ev);
      this.panBy(p.x - pinch.x, p.y - pinch.y);
      if (pinch.d > 0 && p.d > 0) this.zoomAt(p.d / pinch.d, p.x, p.y);
      pinch = p;
    }, { passive: false });
    const touchEnd = (ev) => { pinch = ev.touches.length === 2 ? pair(ev) : null; };
    cv.addEventListener('touchend', touchEnd);
    cv.addEventListener('touchcancel', touchEnd);
    cv.addEventListener('keydown', (ev) => {
      if (ev.key === 'Escape') { this.#setWheelZooms(false); return; }
      const w = this.cssW / 2, h = this.cssH / 2;
      const panX = this.cssW * KEY_PAN, panY = this.cssH * KEY_PAN;
      const actions = {
        '+': () => this.zoomAt(KEY_ZOOM, w, h), '=': () => this.zoomAt(KEY_ZOOM, w, h),
        '-': () => this.zoomAt(1 / KEY_ZOOM, w, h), '_': () => this.zoomAt(1 / KEY_ZOOM, w, h),
        0: () => this.resetView(),
        ArrowLeft: () => this.panBy(panX, 0), ArrowRight: () => this.panBy(-panX, 0),
        ArrowUp: () => this.panBy(0, panY), ArrowDown: () => this.panBy(0, -panY),
      };
      const act = actions[ev.key];
      if (!act) return;
      ev.preventDefault();
      act();
    });
  }

  // The marker nearest to the pointer within HOVER_PX, as {tag, source, fix, ageS, stale}.
  hitTest(px, py) {
    if (!this.tf) return null;
    let best = null, bestD = HOVER_PX;
    for (const [tag, entry] of this.state.tags) {
      for (const s of SOURCES) {
        const tr = entry[s];
        if (!tr || !this.layers[s]) continue;
        const [mx, my] = this.tf.toPx(tr.last.x, tr.last.y);
        const d = Math.hypot(mx - px, my - py);
        if (d <= bestD) { bestD = d; best = { tag, source: s, fix: tr.last, ageS: this.#ageS(tr), stale: this.#isStale(tr) }; }
      }
    }
    return best;
  }

  #reportHover() {
    this.onHover(this.hover ? this.hitTest(this.hover.x, this.hover.y) : null, this.hover);
  }

  #ageS(track) { return this.ageOf ? this.ageOf(track) : Math.max(0, (this.now() - track.receivedAt) / 1000); }

  #isStale(track) { return this.#ageS(track) > this.staleAfterS; }

  // The markers the last frame drew: {tag, source, look, x, y} with the position in CSS px. For
  // tests and the console; nothing on the drawing path builds this.
  drawnMarkers() {
    if (!this.tf) return [];
    const out = [];
    for (const { tag, f, u, stale } of this.lastShown) {
      for (const [source, fix] of [['uwb', u], ['fused', f]]) {
        if (!fix) continue;
        const [x, y] = this.tf.toPx(fix.x, fix.y);
        out.push({ tag, source, look: markerLook(fix, stale), x, y });
      }
    }
    return out;
  }

  // Tags whose newest fix (either source) is older than staleAfterS.
  staleTags() {
    const out = [];
    for (const [tag, entry] of this.state.tags) {
      const tracks = SOURCES.map((s) => entry[s]).filter(Boolean);
      if (tracks.length && tracks.every((tr) => this.#isStale(tr))) out.push(tag);
    }
    return out;
  }

  setGeometry({ anchors, refPoints }) {
    if (anchors) this.anchors = anchors;
    if (refPoints) this.refPoints = refPoints;
    this.geometryVersion += 1;
    this.invalidate(true);
  }

  addOverlay(draw) {
    this.overlays.push(draw);
    this.invalidate(true);
  }

  // grab(px, py) -> {move(px, py), end()} or null, asked on each mouse press (CSS px on the
  // canvas): a handle it returns follows the pointer until the button is released, instead of
  // the press panning the plan.
  addGrabber(grab) {
    this.grabbers.push(grab);
  }

  // The floor plan image (floorplan_layer.js), drawn under the grid, anchors and trails; call
  // again after it or its placement changed.
  setFloorplan(layer) {
    this.floorplan = layer;
    this.geometryVersion += 1;
    this.invalidate(true);
  }

  // hold(true): draw nothing until hold(false). For the page's load, until the data asked for then
  // has come: a first frame of the empty plan costs about as much as the one with data after it,
  // and would delay that one.
  hold(on) {
    if (on === this.held) return;
    this.held = on;
    if (!on) this.invalidate(true);
  }

  setStale(stale) {
    if (stale === this.stale) return;
    this.stale = stale;
    this.invalidate(true);
  }

  setLayer(name, on) {
    this.layers[name] = on;
    this.invalidate(true);
  }

  // Ask for a redraw on the next animation frame; skipped if nothing changed since the last one.
  invalidate(force = false) {
    if (force) this.drawnVersion = -1;
    if (this.pending) return;
    this.pending = true;
    const frame = (now) => {
      if (this.held) { this.pending = false; return; } // hold(false) asks again
      // Frame budget: on a slow machine a redraw waits until the plan has been idle for twice its
      // recent draw time, so animation frames in between stay free for the rest of the page.
      const minGap = 1000 / DATA_REDRAW_HZ - 4; // ms; a little early rather than a frame late
      if (this.drawnVersion !== -1 && (now - this.lastDrawEnd < 2 * this.drawMsAvg || now - this.lastDrawFrame < minGap)) {
        requestAnimationFrame(frame);
        return;
      }
      this.pending = false;
      if (this.drawnVersion === this.state.version) return;
      this.drawnVersion = this.state.version;
      this.lastDrawFrame = now;
      const t0 = performance.now();
      this.#draw();
      const t1 = performance.now();
      const ms = t1 - t0;
      this.lastDrawEnd = t1;
      this.drawMsAvg += 0.2 * (ms - this.drawMsAvg);
      this.drawStats.count += 1;
      this.drawStats.totalMs += ms;
      if (ms > this.drawStats.maxMs) this.drawStats.maxMs = ms;
      this.onDraw(t1);
    };
    requestAnimationFrame(frame);
  }

  #resize() {
    // The root font size follows the viewport width (style.css), so it is read here.
    this.u = Math.min(1.6, Math.max(0.8, (parseFloat(getComputedStyle(document.documentElement).fontSize) || 16) / 16));
    const box = this.canvas.parentElement.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.floor(box.width)), h = Math.max(1, Math.floor(box.height));
    if (w === this.cssW && h === this.cssH && dpr === this.dpr) return;
    this.cssW = w; this.cssH = h; this.dpr = dpr;
    this.canvas.style.width = `${w}px`;
    this.canvas.style.height = `${h}px`;
    this.canvas.width = Math.round(w * dpr);
    this.canvas.height = Math.round(h * dpr);
    this.mainFontSet = null; // resizing resets the context's state
    this.invalidate(true);
  }

  #mainFont(font) {
    if (this.mainFontSet === font) return;
    this.ctx.font = font;
    this.mainFontSet = font;
  }

  #font(px, weight = 400) {
    return `${weight} ${Math.max(10, Math.round(px * this.u))}px system-ui, sans-serif`;
  }

  #readColors() {
    const s = getComputedStyle(document.documentElement);
    return {
      bg: cssVar(s, '--plan-bg', '#fff'),
      grid: cssVar(s, '--plan-grid', '#e5e7eb'),
      gridMajor: cssVar(s, '--plan-grid-major', '#cbd5e1'),
      axis: cssVar(s, '--plan-axis', '#475569'),
      text: cssVar(s, '--plan-text', '#1f2937'),
      anchor: cssVar(s, '--c-anchor', '#111827'),
      ref: cssVar(s, '--c-ref', '#6b7280'),
      uwb: cssVar(s, '--c-uwb', '#d55e00'),
      fused: cssVar(s, '--c-fused', '#0072b2'),
      halo: cssVar(s, '--plan-bg', '#fff'),
    };
  }

  #draw() {
    const { ctx, cssW: W, cssH: H } = this;
    if (!this.colors) { this.colors = this.#readColors(); this.colorsVersion += 1; }
    const c = this.colors;
    const u = this.u;
    const pad = { left: PAD.left * u, right: PAD.right * u, top: PAD.top * u, bottom: PAD.bottom * u };
    const rect = { x: pad.left, y: pad.top, w: W - pad.left - pad.right, h: H - pad.top - pad.bottom };
    if (rect.w < 40 || rect.h < 40) {
      ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
      ctx.fillStyle = c.bg;
      ctx.fillRect(0, 0, W, H);
      return;
    }
    const tf = this.#viewTransform(rect);
    this.tf = tf;

    // The grid, axes, anchors and reference points change only with the view, the size or the
    // geometry: they are drawn once into an offscreen canvas and copied in each frame.
    const key = [W, H, this.dpr, u, this.view.zoom, tf.centre.cx, tf.centre.cy, this.geometryVersion, this.colorsVersion].join('|');
    if (key !== this.staticKey) {
      this.staticKey = key;
      this.sprites.clear(); // size, pixel ratio or colours may have changed
      const sc = this.staticCanvas || (this.staticCanvas = document.createElement('canvas'));
      sc.width = this.canvas.width;
      sc.height = this.canvas.height;
      const main = this.ctx;
      this.ctx = sc.getContext('2d');
      try {
        this.ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
        this.ctx.fillStyle = c.bg;
        this.ctx.fillRect(0, 0, W, H);
        this.floorplan?.draw(this.ctx, tf, rect, this.dpr);
        this.#drawGrid(tf, rect, c);
        this.ctx.save();
        this.ctx.beginPath();
        this.ctx.rect(rect.x, rect.y, rect.w, rect.h);
        this.ctx.clip();
        this.#drawReferencePoints(tf, c);
        this.#drawAnchors(tf, c);
        this.ctx.restore();
      } finally {
        this.ctx = main;
      }
    }
    const geo = { tf, dpr: this.dpr, rect, colors: c, layers: this.layers, staticCanvas: this.staticCanvas };
    if (this.layers.trails) {
      this.trails.sync(this.state, `${key}|${this.layers.uwb}|${this.layers.fused}`, geo);
      this.trails.drawInto(ctx, geo); // the grid with the trails over it
    } else {
      this.state.drainTrailLog();
      this.trails.key = null; // drawn again from the state when trails come back on
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.drawImage(this.staticCanvas, 0, 0);
    }
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    // Setting a font re-resolves it against the page's style (a style recalculation if the page
    // changed since), so it is set only when it differs, and outside save/restore, which would undo it.
    this.#mainFont(this.#font(12, 600));
    ctx.save();
    ctx.beginPath();
    ctx.rect(rect.x, rect.y, rect.w, rect.h);
    ctx.clip();
    for (const draw of this.overlays) draw(ctx, tf, c, this.u);
    this.#drawFixes(tf, c);
    ctx.restore();
    if (this.stale && this.state.tags.size > 0) {
      // Veil the whole plot so nobody mistakes the last known positions for live ones.
      ctx.globalAlpha = 0.55;
      ctx.fillStyle = c.bg;
      ctx.fillRect(rect.x, rect.y, rect.w, rect.h);
      ctx.globalAlpha = 1;
      this.#mainFont(this.#font(13, 600));
      ctx.textAlign = 'right';
      ctx.textBaseline = 'top';
      ctx.fillStyle = c.text;
      ctx.fillText('not live: last known positions', rect.x + rect.w - 8 * this.u, rect.y + 8 * this.u);
    }
  }

  // The auto-fit box, zoomed and re-centred by the user's view.
  #viewTransform(rect) {
    const fit = fitBox([...this.anchors, ...this.refPoints]);
    const v = this.view;
    const cx = v.cx ?? (fit.minX + fit.maxX) / 2, cy = v.cy ?? (fit.minY + fit.maxY) / 2;
    const hx = (fit.maxX - fit.minX) / 2 / v.zoom, hy = (fit.maxY - fit.minY) / 2 / v.zoom;
    const tf = makeTransform({ minX: cx - hx, maxX: cx + hx, minY: cy - hy, maxY: cy + hy }, rect);
    const px0 = rect.x + rect.w / 2, py0 = rect.y + rect.h / 2;
    tf.centre = { cx, cy };
    tf.toWorld = (px, py) => [cx + (px - px0) / tf.scale, cy - (py - py0) / tf.scale];
    return tf;
  }

  #drawGrid(tf, rect, c) {
    const { ctx } = this;
    const v = tf.visible;
    const step = niceStep(Math.max(v.maxX - v.minX, v.maxY - v.minY), Math.max(rect.w, rect.h));
    const digits = stepDigits(step);
    const xs = ticks(v.minX, v.maxX, step), ys = ticks(v.minY, v.maxY, step);

    ctx.lineWidth = 1;
    for (const x of xs) {
      const [px] = tf.toPx(x, 0);
      ctx.strokeStyle = Math.abs(x) < 1e-9 ? c.axis : c.grid;
      ctx.beginPath(); ctx.moveTo(Math.round(px) + 0.5, rect.y); ctx.lineTo(Math.round(px) + 0.5, rect.y + rect.h); ctx.stroke();
    }
    for (const y of ys) {
      const [, py] = tf.toPx(0, y);
      ctx.strokeStyle = Math.abs(y) < 1e-9 ? c.axis : c.grid;
      ctx.beginPath(); ctx.moveTo(rect.x, Math.round(py) + 0.5); ctx.lineTo(rect.x + rect.w, Math.round(py) + 0.5); ctx.stroke();
    }
    ctx.strokeStyle = c.gridMajor;
    ctx.strokeRect(rect.x + 0.5, rect.y + 0.5, rect.w - 1, rect.h - 1);

    ctx.fillStyle = c.text;
    ctx.font = this.#font(12);
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (const x of xs) ctx.fillText(x.toFixed(digits), tf.toPx(x, 0)[0], rect.y + rect.h + 5 * this.u);
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const y of ys) ctx.fillText(y.toFixed(digits), rect.x - 6 * this.u, tf.toPx(0, y)[1]);

    ctx.font = this.#font(12, 600);
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    ctx.fillText('x (m)', rect.x + rect.w / 2, rect.y + rect.h + 40 * this.u);
    ctx.save();
    ctx.translate(14 * this.u, rect.y + rect.h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText('y (m)', 0, 0);
    ctx.restore();
  }

  #drawReferencePoints(tf, c) {
    const { ctx } = this;
    if (this.refPoints.length === 0) return;
    // The vehicle's path through the points, in order, as a faint dashed line.
    ctx.strokeStyle = c.ref;
    ctx.globalAlpha = 0.45;
    ctx.setLineDash([4, 4]);
    ctx.lineWidth = 1;
    ctx.beginPath();
    this.refPoints.forEach((p, i) => {
      const [px, py] = tf.toPx(p.x, p.y);
      if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
    });
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.globalAlpha = 1;

    ctx.font = this.#font(11, 600);
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    for (const p of this.refPoints) {
      const [px, py] = tf.toPx(p.x, p.y);
      ctx.beginPath();
      ctx.arc(px, py, 10 * this.u, 0, 2 * Math.PI);
      ctx.fillStyle = c.bg;
      ctx.fill();
      ctx.lineWidth = 1.5;
      ctx.strokeStyle = c.ref;
      ctx.stroke();
      ctx.fillStyle = c.ref;
      ctx.fillText(String(p.id), px, py + 0.5);
    }
  }

  #drawAnchors(tf, c) {
    const { ctx } = this;
    ctx.font = this.#font(12, 600);
    ctx.textBaseline = 'top';
    const [midX] = tf.toPx((tf.visible.minX + tf.visible.maxX) / 2, 0);
    for (const a of this.anchors) {
      const [px, py] = tf.toPx(a.x, a.y);
      ctx.beginPath();
      const k = this.u;
      ctx.moveTo(px, py - 9 * k);
      ctx.lineTo(px + 8 * k, py + 6 * k);
      ctx.lineTo(px - 8 * k, py + 6 * k);
      ctx.closePath();
      ctx.fillStyle = c.anchor;
      ctx.fill();
      // Label on the inner side so that anchors near the edge keep their label in view.
      const right = px <= midX;
      ctx.textAlign = right ? 'left' : 'right';
      ctx.fillText(String(a.id), px + (right ? 9 : -9) * k, py + 4 * k);
    }
  }

  // Markers in batches of one kind (ellipses, then UWB, then fused, then labels), so that every
  // marker sits above every ellipse and the canvas state changes once per batch, not per tag.
  #drawFixes(tf, c) {
    const { ctx } = this;
    const shown = [];
    for (const [tag, entry] of this.state.tags) {
      const f = entry.fused && this.layers.fused ? entry.fused.last : null;
      const u = entry.uwb && this.layers.uwb ? entry.uwb.last : null;
      if (!f && !u) continue;
      const stale = [entry.fused, entry.uwb].filter(Boolean).every((tr) => this.#isStale(tr));
      shown.push({ tag, f, u, stale });
    }
    this.lastShown = shown;
    const dpr = this.dpr;
    ctx.setTransform(1, 0, 0, 1, 0, 0); // sprites are copied in device pixels (the clip stays)
    if (this.layers.ellipse) {
      for (const { f, stale } of shown) if (f && !stale) this.#drawEllipse(tf, f, c.fused);
    }
    for (const { u, stale } of shown) {
      if (!u) continue;
      const [px, py] = tf.toPx(u.x, u.y);
      blit(ctx, this.#markerSprite('uwb', markerLook(u, stale), c), px, py, dpr);
    }
    for (const { f, stale } of shown) {
      if (!f) continue;
      const [px, py] = tf.toPx(f.x, f.y);
      blit(ctx, this.#markerSprite('fused', markerLook(f, stale), c), px, py, dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const labels = shown.length > 1;
    // (The label font is set by #draw.)
    ctx.textAlign = 'left';
    ctx.textBaseline = 'bottom';
    ctx.fillStyle = c.text;
    for (const { tag, f, u, stale } of shown) {
      if (!labels && !stale) continue;
      const lead = f || u;
      const [px, py] = tf.toPx(lead.x, lead.y);
      ctx.fillText(stale ? `${labels ? `${tag} ` : ''}stale` : tag, px + 10 * this.u, py - 8 * this.u);
    }
  }

  // The 95 % ellipse: a cached bitmap per shape (semi-axes to half a pixel, angle to a degree:
  // converged filters keep their shape, and 100 tags then cost 100 copies), a path if it is huge.
  #drawEllipse(tf, f, color) {
    const e = covarianceEllipse(f.sxx, f.syy, f.sxy, K95_2D);
    if (!e || !(e.a > 0)) return;
    const { ctx } = this;
    const [px, py] = tf.toPx(f.x, f.y);
    const a = Math.min(e.a * tf.scale, 4000), b = Math.max(0.5, Math.min(e.b * tf.scale, 4000));
    const paint = (g, x, y, aa, bb, angle) => {
      g.beginPath();
      // Canvas y points down, so the world angle changes sign.
      g.ellipse(x, y, aa, bb, -angle, 0, 2 * Math.PI);
      g.globalAlpha = 0.12;
      g.fillStyle = color;
      g.fill();
      g.globalAlpha = 0.6;
      g.strokeStyle = color;
      g.lineWidth = 1;
      g.stroke();
      g.globalAlpha = 1;
    };
    if (a > SPRITE_ELLIPSE_MAX_PX) {
      ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
      paint(ctx, px, py, a, b, e.angle);
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      return;
    }
    const qa = Math.round(a * 2) / 2, qb = Math.max(0.5, Math.round(b * 2) / 2);
    const qdeg = Math.round((e.angle * 180) / Math.PI) % 180;
    const key = `e|${qa}|${qb}|${qdeg}|${color}`;
    blit(ctx, this.sprites.get(key, qa + 2, this.dpr, (g) => paint(g, 0, 0, qa, qb, (qdeg * Math.PI) / 180)), px, py, this.dpr);
  }

  // One sprite per (kind, look): at most 8, drawn once each (marker_paint.js draws them).
  #markerSprite(kind, look, c) {
    const r = 7 * this.u;
    return this.sprites.get(`m|${kind}|${look}`, r + 4, this.dpr, (g) => paintMarker(g, kind, look, r, this.u, c[kind], c.halo));
  }
}
