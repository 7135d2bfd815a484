// The zones panel: the zones drawn on the live plan (zone_layer.js), listed with who is inside
// each now (GET /api/v1/zones, then the stream's zone events), and edited by an admin: name a
// zone, click its outline's vertices on the plan, finish it, delete zones, and save the set with
// its dwell time (PUT /api/v1/zones; the server validates the outline and names a bad field).
// A saved zone is edited in place: Edit selects it, its corners are dragged on the plan, its name
// and height bounds typed in the form (refused beside the field, field_check.js); Save stores the
// list with it, Cancel puts it back as it was.
// Nothing is stored before Save; the status line reports every outcome (action_report.js).
// The stored events download as CSV (GET /api/v1/zone-events.csv), of one zone or all, up to now,
// named by zone and time (download_name.js).

import { getJson, zoneEventsCsvUrl } from './api.js';
import { saveCsv } from './csv_download.js';
import { zoneEventsCsvName } from './download_name.js';
import { ActionReport } from './action_report.js';
import { drawZones, zoneColor } from './zone_layer.js';
import { ZoneOccupancy, zoneIdFor } from './zone_state.js';
import { checkFields, clearFieldError, readNumber, showFieldError, textCheck } from './field_check.js';

const CLICK_SLOP_PX = 4; // a press that moved further was a pan, not a vertex
const HANDLE_PX = 10;    // CSS px: how near a corner of the zone being edited a press takes it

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
  // el: {body, name, draw, finish, cancel, dwell, save, status, hint,
  //      edit, editId, editName, editZMin, editZMax, editSave, editCancel, eventsZone, eventsCsv};
  // plan: the live PlanView; serverNow(): the server's clock, epoch ms (server_clock.js).
  constructor(el, plan, { serverNow = () => Date.now() } = {}) {
    this.el = el;
    this.plan = plan;
    this.serverNow = serverNow;
    this.occupancy = new ZoneOccupancy();
    this.edited = null;   // the zone list being edited (null: as the server has it)
    this.draft = null;    // {name, points: [[x, y], ...]} while an outline is being drawn
    this.editing = null;  // {id, zone}: the zone selected for editing, a copy until saved
    this.actions = new ActionReport(el.status);
    this.log = this.actions.log;
    plan.addOverlay((ctx, tf, colors, u) => drawZones(ctx, tf, {
      zones: this.shown, occupants: (id) => this.occupancy.occupants(id), draft: this.draft && this.draft.points,
      selected: this.editing && this.editing.id,
    }, colors, u));
    plan.addGrabber((px, py) => this.#grabCorner(px, py));
    this.#bindPlanClicks(plan.canvas);
    el.draw.addEventListener('click', () => this.startDrawing());
    el.finish.addEventListener('click', () => this.finishDrawing());
    el.cancel.addEventListener('click', () => this.cancelDrawing());
    el.save.addEventListener('click', () => this.save());
    el.editSave.addEventListener('click', () => this.saveEdit());
    el.eventsCsv.addEventListener('click', (ev) => { ev.preventDefault(); this.downloadEvents(); });
    el.editCancel.addEventListener('click', () => this.cancelEdit());
    el.editName.addEventListener('input', () => {
      // The plan's label follows the name as it is typed; an empty one is refused at Save.
      if (this.editing && el.editName.value.trim()) { this.editing.zone.name = el.editName.value.trim(); this.plan.invalidate(true); }
    });
    this.#renderButtons();
  }

  // The zones as the page shows them: the server's list or the unsaved one, with the zone being
  // edited in its edited form.
  get shown() {
    const list = this.edited || this.occupancy.zones;
    if (!this.editing) return list;
    return list.map((z) => (z.id === this.editing.id ? this.editing.zone : z));
  }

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

  // Stores the zone list as shown (with the zone being edited, as edited). true when stored.
  async save(action = 'Save zones') {
    const dwell = this.el.dwell.value.trim() === '' ? 1 : Number(this.el.dwell.value);
    if (!Number.isFinite(dwell) || dwell < 0) { this.actions.refuse(action, 'the dwell time must be a number of seconds, 0 or more'); return false; }
    const zones = this.shown.map(({ id, name, polygon, z_min: zMin, z_max: zMax }) => ({ id, name, polygon, z_min: zMin, z_max: zMax }));
    const { ok, r, error } = await this.actions.send(action, 'PUT', '/api/v1/zones', { zones, dwell_s: dwell });
    if (!ok) {
      if (this.editing && error) this.#markServerField(zones.findIndex((z) => z.id === this.editing.id), error.message);
      return false;
    }
    this.edited = null;
    this.#endEditing();
    this.#adopt(r);
    this.actions.report(action, true, `${zones.length} zone${zones.length === 1 ? '' : 's'} stored (dwell ${r.dwell_s} s)`);
    return true;
  }

  // Selects a zone for editing: its corners get handles on the plan, the form its name and bounds.
  startEditing(id) {
    if (this.draft || this.editing) return;
    const z = this.shown.find((q) => q.id === id);
    if (!z) return;
    this.editing = { id, zone: { ...z, polygon: z.polygon.map((p) => [...p]) } };
    const { edit, editId, editName, editZMin, editZMax } = this.el;
    editId.textContent = id;
    editName.value = z.name;
    editZMin.value = Number.isFinite(z.z_min) ? String(z.z_min) : '';
    editZMax.value = Number.isFinite(z.z_max) ? String(z.z_max) : '';
    for (const input of [editName, editZMin, editZMax]) clearFieldError(input);
    edit.hidden = false;
    this.plan.canvas.scrollIntoView({ block: 'nearest' });
    this.el.hint.textContent = `Drag the corners of "${z.name}" on the plan; Save stores the zone, Cancel puts it back.`;
    this.#changed();
  }

  // The form's values into the edited zone, then the list stored; a bad field is refused beside it.
  async saveEdit() {
    if (!this.editing) return;
    const { editName, editZMin, editZMax } = this.el;
    const action = `Save zone ${this.editing.id}`;
    const zMin = readNumber(editZMin, { optional: true });
    const zMax = readNumber(editZMax, { optional: true });
    const below = !zMin.error && !zMax.error && zMin.value !== null && zMax.value !== null && zMax.value < zMin.value;
    const bad = checkFields([
      [editName, textCheck('the zone\'s name')],
      [editZMin, () => zMin.error || ''],
      [editZMax, () => zMax.error || (below ? 'below z min: enter z min or more, or empty for no bound' : '')],
    ]);
    if (bad) { this.actions.refuse(action, 'correct the field marked; nothing was saved'); return; }
    Object.assign(this.editing.zone, { name: editName.value.trim(), z_min: zMin.value, z_max: zMax.value });
    await this.save(action);
  }

  // The events of the chosen zone (or every zone) stored up to now, saved as a named CSV file.
  async downloadEvents() {
    const filter = { to: Math.round(this.serverNow()) };
    if (this.el.eventsZone.value) filter.zone = this.el.eventsZone.value;
    const name = zoneEventsCsvName(filter);
    this.el.eventsCsv.href = zoneEventsCsvUrl(filter);
    this.el.eventsCsv.download = name;
    try {
      const bytes = await saveCsv(this.el.eventsCsv.getAttribute('href'), name);
      this.actions.report('Download zone events', true, `saved ${name} (${(bytes / 1e3).toFixed(1)} kB)`);
    } catch (e) {
      this.actions.report('Download zone events', false, e.message, e.status);
    }
  }

  // Drops the edit: the zone is drawn and listed as it was before Edit.
  cancelEdit() {
    if (!this.editing) return;
    const { id } = this.editing;
    this.#endEditing();
    this.actions.report(`Edit zone ${id}`, true, 'cancelled; the zone is as it was');
    this.#changed();
  }

  snapshot() {
    return {
      zones: this.shown.map((z) => ({ id: z.id, name: z.name, polygon: z.polygon, z_min: z.z_min, z_max: z.z_max, occupants: this.occupancy.occupants(z.id) })),
      unsaved: this.edited !== null,
      editing: this.editing ? this.editing.id : null,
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

  #endEditing() {
    if (!this.editing) return;
    this.editing = null;
    this.el.edit.hidden = true;
    this.el.hint.textContent = '';
  }

  // A press near a corner of the zone being edited moves that corner (keeping where on the handle
  // it was taken); anywhere else the plan pans as usual.
  #grabCorner(px, py) {
    const tf = this.plan.tf;
    if (!this.editing || !tf) return null;
    const poly = this.editing.zone.polygon;
    let k = -1, best = HANDLE_PX;
    poly.forEach(([x, y], i) => {
      const [hx, hy] = tf.toPx(x, y);
      const d = Math.hypot(hx - px, hy - py);
      if (d <= best) { best = d; k = i; }
    });
    if (k < 0) return null;
    const [wx, wy] = tf.toWorld(px, py);
    const off = [poly[k][0] - wx, poly[k][1] - wy];
    return {
      move: (mx, my) => {
        const [x, y] = this.plan.tf.toWorld(mx, my);
        poly[k] = [round3(x + off[0]), round3(y + off[1])];
        this.plan.invalidate(true);
      },
      end: () => this.#renderList(),
    };
  }

  // A refusal of the server that names a field of the zone being edited is shown beside that field
  // too ("zones[2].z_max: below z_min"); an outline's problem stays on the status line.
  #markServerField(index, message) {
    const m = /\bzones\[(\d+)\]\.(name|z_min|z_max): (.*)$/.exec(message || '');
    if (!m || Number(m[1]) !== index) return;
    const input = { name: this.el.editName, z_min: this.el.editZMin, z_max: this.el.editZMax }[m[2]];
    showFieldError(input, m[3]);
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
    const editing = this.editing !== null;
    this.el.draw.disabled = drawing || editing;
    this.el.finish.disabled = !drawing || this.draft.points.length < 3;
    this.el.cancel.disabled = !drawing;
    // While a zone is edited its own Save stores the list; one Save at a time.
    this.el.save.disabled = editing;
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
      const button = (text, label, onClick) => {
        const b = document.createElement('button');
        b.type = 'button';
        b.className = 'small-btn';
        b.textContent = text;
        b.setAttribute('aria-label', label);
        b.disabled = this.editing !== null || this.draft !== null;
        b.addEventListener('click', onClick);
        return b;
      };
      act.append(button('Edit', `Edit zone ${z.name}`, () => this.startEditing(z.id)),
        ' ', button('Delete', `Delete zone ${z.name}`, () => this.remove(z.id)));
      if (this.editing && this.editing.id === z.id) tr.classList.add('selected');
      tr.append(name, id, area, occ, act);
      body.append(tr);
    });
    body.closest('table').classList.toggle('is-empty', this.shown.length === 0);
    this.#renderEventZones();
  }

  // The download's zone choice: every zone, or one of the stored ones (events are of stored zones).
  #renderEventZones() {
    const select = this.el.eventsZone;
    const zones = this.occupancy.zones;
    const want = ['', ...zones.map((z) => z.id)];
    if ([...select.options].map((o) => o.value).join('\n') === want.join('\n')) return;
    const kept = select.value;
    select.replaceChildren(new Option('every zone', ''), ...zones.map((z) => new Option(`${z.name} (${z.id})`, z.id)));
    select.value = want.includes(kept) ? kept : '';
  }
}
