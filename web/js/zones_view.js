// The zones panel: the zones drawn on the live plan (zone_layer.js), listed with who is inside
// each now (GET /api/v1/zones, then the stream's zone events), and edited by an admin: name a
// zone, click its outline's vertices on the plan, finish it, delete zones, and save the set with
// its dwell time (PUT /api/v1/zones; the server validates the outline and names a bad field).
// Nothing is stored before Save; the status line reports every outcome (action_report.js).

import { getJson } from './api.js';
import { ActionReport } from './action_report.js';
import { drawZones, zoneColor } from './zone_layer.js';
import { ZoneOccupancy, zoneIdFor } from './zone_state.js';

const CLICK_SLOP_PX = 4; // a press that moved further was a pan, not a vertex

const round3 = (v) => Math.round(v * 1000) / 1000;

function areaM2(polygon) {
  let s = 0;
  for (let i = 0; i < polygon.length; i += 1) {
    const [x0, y0] = polygon[i], [x1, y1] = polygon[(i + 1) % polygon.length];
    s += x0 * y1 - x1 * y0;
  }
  return Math.abs(s) / 2;
}

export class ZonesView {
  // el: {body, name, draw, finish, cancel, dwell, save, status, hint}; plan: the live PlanView.
  constructor(el, plan) {
    this.el = el;
    this.plan = plan;
    this.occupancy = new ZoneOccupancy();
    this.edited = null;   // the zone list being edited (null: as the server has it)
    this.draft = null;    // {name, points: [[x, y], ...]} while an outline is being drawn
    this.actions = new ActionReport(el.status);
    this.log = this.actions.log;
    plan.addOverlay((ctx, tf, colors, u) => drawZones(ctx, tf, {
      zones: this.shown, occupants: (id) => this.occupancy.occupants(id), draft: this.draft && this.draft.points,
    }, colors, u));
    this.#bindPlanClicks(plan.canvas);
    el.draw.addEventListener('click', () => this.startDrawing());
    el.finish.addEventListener('click', () => this.finishDrawing());
    el.cancel.addEventListener('click', () => this.cancelDrawing());
    el.save.addEventListener('click', () => this.save());
    this.#renderButtons();
  }

  get shown() { return this.edited || this.occupancy.zones; }

  async load() {
    try {
      const answer = await getJson('/api/v1/zones');
      this.#adopt(answer);
    } catch (e) {
      this.actions.report('Load zones', false, e.message, e.status);
    }
  }

  // Zone events of a stream batch.
  onEvents(events) {
    let changed = false;
    for (const ev of events) if (this.occupancy.apply(ev)) changed = true;
    if (changed) { this.#renderList(); this.plan.invalidate(); }
  }

  startDrawing() {
    const name = this.el.name.value.trim();
    if (!name) { this.actions.refuse('Draw zone', 'enter the zone\'s name first'); return; }
    this.draft = { name, points: [] };
    // On a narrow screen the panel sits below the plan: bring the plan up to be clicked on.
    this.plan.canvas.scrollIntoView({ block: 'nearest' });
    this.el.hint.textContent = `Click the corners of "${name}" on the plan, then Finish (at least 3 corners).`;
    this.#renderButtons();
    this.plan.invalidate(true);
  }

  addVertex(x, y) {
    if (!this.draft) return;
    this.draft.points.push([round3(x), round3(y)]);
    this.el.hint.textContent = `"${this.draft.name}": ${this.draft.points.length} corner${this.draft.points.length === 1 ? '' : 's'}; Finish when done.`;
    this.#renderButtons();
    this.plan.invalidate(true);
  }

  finishDrawing() {
    if (!this.draft) return;
    if (this.draft.points.length < 3) {
      this.actions.refuse('Finish zone', `a zone needs at least 3 corners; ${this.draft.points.length} clicked so far`);
      return;
    }
    const list = [...this.shown];
    const id = zoneIdFor(this.draft.name, new Set(list.map((z) => z.id)));
    list.push({ id, name: this.draft.name, polygon: this.draft.points, z_min: null, z_max: null });
    this.edited = list;
    this.actions.report('Finish zone', true, `"${this.draft.name}" (id ${id}) added; Save zones stores it`);
    this.draft = null;
    this.el.name.value = '';
    this.el.hint.textContent = '';
    this.#changed();
  }

  cancelDrawing() {
    this.draft = null;
    this.el.hint.textContent = '';
    this.#renderButtons();
    this.plan.invalidate(true);
  }

  remove(id) {
    this.edited = this.shown.filter((z) => z.id !== id);
    this.actions.report(`Delete zone ${id}`, true, 'removed from the list; Save zones stores it');
    this.#changed();
  }

  async save() {
    const dwell = this.el.dwell.value.trim() === '' ? 1 : Number(this.el.dwell.value);
    if (!Number.isFinite(dwell) || dwell < 0) { this.actions.refuse('Save zones', 'the dwell time must be a number of seconds, 0 or more'); return; }
    const zones = this.shown.map(({ id, name, polygon, z_min: zMin, z_max: zMax }) => ({ id, name, polygon, z_min: zMin, z_max: zMax }));
    const { ok, r } = await this.actions.send('Save zones', 'PUT', '/api/v1/zones', { zones, dwell_s: dwell });
    if (!ok) return;
    this.edited = null;
    this.#adopt(r);
    this.actions.report('Save zones', true, `${zones.length} zone${zones.length === 1 ? '' : 's'} stored (dwell ${r.dwell_s} s)`);
  }

  snapshot() {
    return {
      zones: this.shown.map((z) => ({ id: z.id, name: z.name, polygon: z.polygon, occupants: this.occupancy.occupants(z.id) })),
      unsaved: this.edited !== null,
      draft: this.draft ? this.draft.points.slice() : null,
      events: this.occupancy.events,
      lastEvent: this.occupancy.lastEvent,
      log: this.log.slice(),
    };
  }

  #adopt(answer) {
    this.occupancy.setZones(answer.zones);
    if (document.activeElement !== this.el.dwell) this.el.dwell.value = String(answer.dwell_s);
    this.#changed();
  }

  #changed() {
    this.#renderList();
    this.#renderButtons();
    this.plan.invalidate(true);
  }

  #bindPlanClicks(canvas) {
    let down = null;
    canvas.addEventListener('pointerdown', (ev) => { down = { x: ev.clientX, y: ev.clientY }; });
    canvas.addEventListener('click', (ev) => {
      if (!this.draft || !this.plan.tf) return;
      if (down && Math.hypot(ev.clientX - down.x, ev.clientY - down.y) > CLICK_SLOP_PX) return;
      const r = canvas.getBoundingClientRect();
      const [x, y] = this.plan.tf.toWorld(ev.clientX - r.left, ev.clientY - r.top);
      this.addVertex(x, y);
    });
  }

  #renderButtons() {
    const drawing = this.draft !== null;
    this.el.draw.disabled = drawing;
    this.el.finish.disabled = !drawing || this.draft.points.length < 3;
    this.el.cancel.disabled = !drawing;
    this.el.save.textContent = this.edited ? 'Save zones (unsaved changes)' : 'Save zones';
  }

  #renderList() {
    const body = this.el.body;
    body.replaceChildren();
    this.shown.forEach((z, i) => {
      const tr = document.createElement('tr');
      tr.dataset.zone = z.id;
      const name = document.createElement('th');
      name.scope = 'row';
      const sw = document.createElement('span');
      sw.className = 'swatch';
      sw.style.background = zoneColor(i);
      sw.setAttribute('aria-hidden', 'true');
      name.append(sw, z.name);
      const id = document.createElement('td');
      id.textContent = z.id;
      const area = document.createElement('td');
      area.className = 'num';
      area.textContent = `${areaM2(z.polygon).toFixed(2)} m²`;
      const occ = document.createElement('td');
      occ.className = 'occupants';
      const tags = this.occupancy.occupants(z.id);
      occ.textContent = tags.length ? tags.join(', ') : '–';
      occ.dataset.count = String(tags.length);
      const act = document.createElement('td');
      const del = document.createElement('button');
      del.type = 'button';
      del.className = 'small-btn';
      del.textContent = 'Delete';
      del.setAttribute('aria-label', `Delete zone ${z.name}`);
      del.addEventListener('click', () => this.remove(z.id));
      act.append(del);
      tr.append(name, id, area, occ, act);
      body.append(tr);
    });
    body.closest('table').classList.toggle('is-empty', this.shown.length === 0);
  }
}
