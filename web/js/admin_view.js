// Administration with an admin token: edit anchors and reference points, start and stop a run,
// mark the tag's arrival at a point. The token is the tab's one token (api.js: typed in here or
// given as `?token=`, kept in sessionStorage); a read token typed here unlocks reading only.
// Every action reports its outcome in the status line, with the HTTP status when refused.

import { requestJson, storedToken, setToken } from './api.js';
import { ActionReport } from './action_report.js';
import { askToConfirm } from './confirm_dialog.js';
import { localStamp } from './time_zone.js';
import { checkFields, numberCheck, textCheck, readNumber } from './field_check.js';

function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function numberInput(value, label) {
  return el('input', { type: 'number', step: 'any', value: String(value), 'aria-label': label, inputmode: 'decimal', required: '' });
}

export class AdminView {
  constructor(el, { onChanged = () => {}, currentRun = () => null, onToken = () => {} } = {}) {
    this.el = el; // {tokenForm, token, tokenState, forget, status, anchorsBody, addAnchor, saveAnchors, pointsBody, newPoint, runName, startRun, stopRun, runState, arrivalTag, arrivalPoint, arrivalT, markArrival, confirmDialog}
    this.onChanged = onChanged;
    this.currentRun = currentRun;
    this.anchors = [];
    this.points = [];
    this.actions = new ActionReport(el.status);
    this.log = this.actions.log; // outcomes, newest last (tests read it)

    el.token.value = '';
    el.tokenForm.addEventListener('submit', (ev) => {
      ev.preventDefault();
      setToken(el.token.value);
      el.token.value = '';
      this.#renderTokenState();
      this.#checkToken();
      onToken();
    });
    el.forget.addEventListener('click', () => { setToken(''); this.#renderTokenState(); onToken(); });
    // A new anchor's coordinates start empty: saving it before they are measured is refused, not (0, 0, 0).
    el.addAnchor.addEventListener('click', () => this.#anchorRow({ id: `A${this.el.anchorsBody.rows.length}`, x: '', y: '', z: '' }, true));
    el.saveAnchors.addEventListener('click', () => this.saveAnchors());
    el.newPoint.addEventListener('submit', (ev) => { ev.preventDefault(); this.addPoint(); });
    el.startRun.addEventListener('click', () => this.startRun());
    el.stopRun.addEventListener('click', () => this.stopRun());
    el.markArrival.addEventListener('click', () => this.markArrival());
    this.#renderTokenState();
    this.#checkToken();
  }

  get token() { return storedToken(); }

  // Asks the server about the tab's token at once (it checks any token sent, even where none is
  // needed), so a mistyped or revoked one is called so here, not by each panel failing later.
  async #checkToken() {
    const token = this.token;
    if (!token) return;
    const s = this.el.tokenState;
    try {
      await requestJson('GET', '/api/v1/health', { token, timeoutMs: 5000 });
      if (this.token !== token) return;
      s.textContent = 'token set for this tab: the server accepts it';
      s.dataset.state = 'accepted';
    } catch (e) {
      if (this.token !== token) return;
      s.textContent = e.status === 401
        ? 'the server refused this token (unknown or revoked): enter another one (`uwbfuse token list` shows them)'
        : `token set for this tab; not checked (${e.message})`;
      s.dataset.state = e.status === 401 ? 'refused' : 'unchecked';
    }
  }

  #renderTokenState() {
    this.el.tokenState.textContent = this.token ? 'token set for this tab: checking it' : 'no token: changes will be refused';
    this.el.tokenState.dataset.state = this.token ? 'checking' : 'none';
    this.el.forget.disabled = !this.token;
  }


  // ---- geometry ------------------------------------------------------------------------------
  setGeometry({ anchors, refPoints }) {
    if (anchors && !this.el.anchorsBody.contains(document.activeElement)) {
      this.anchors = anchors;
      this.el.anchorsBody.replaceChildren();
      for (const a of anchors) this.#anchorRow(a);
    }
    if (refPoints && !this.el.pointsBody.contains(document.activeElement)) {
      this.points = refPoints;
      this.el.pointsBody.replaceChildren();
      for (const p of refPoints) this.#pointRow(p);
      const sel = this.el.arrivalPoint;
      const keep = sel.value;
      sel.replaceChildren(...refPoints.map((p) => new Option(`${p.id}: ${p.name}`, String(p.id))));
      if (keep) sel.value = keep;
    }
  }

  #anchorRow(a, focus = false) {
    const tr = el('tr');
    const id = el('input', { type: 'text', value: a.id, 'aria-label': 'anchor id', maxlength: '16', required: '', size: '5' });
    tr.append(el('td'), el('td'), el('td'), el('td'), el('td'));
    tr.cells[0].append(id);
    ['x', 'y', 'z'].forEach((k, i) => tr.cells[i + 1].append(numberInput(a[k], `anchor ${a.id} ${k} (m)`)));
    const rm = el('button', { type: 'button', class: 'small-btn' }, 'Remove');
    rm.addEventListener('click', () => tr.remove());
    tr.cells[4].append(rm);
    this.el.anchorsBody.append(tr);
    if (focus) id.focus();
  }

  async saveAnchors() {
    const rows = [...this.el.anchorsBody.rows].map((tr) => [...tr.querySelectorAll('input')]);
    const bad = checkFields(rows.flatMap(([id, ...xyz]) => [[id, textCheck('the anchor id')], ...xyz.map((i) => [i, numberCheck({ unit: 'm' })])]));
    if (bad) {
      // The status line names the first row refused; every refused field is marked beside it.
      const row = rows.find((inputs) => inputs.some((i) => i.getAttribute('aria-invalid') === 'true'));
      const missing = ['x', 'y', 'z'].filter((k, i) => row[i + 1].getAttribute('aria-invalid') === 'true');
      const id = row[0].value.trim();
      const what = !id ? 'an anchor has no id' : `anchor "${id}" has no ${missing.join(', ')} (m)`;
      this.actions.refuse('Save anchors', `${what}: fill it in or remove the row; nothing was saved`);
      return;
    }
    const anchors = rows.map(([id, x, y, z]) => ({ id: id.value.trim(), x: Number(x.value), y: Number(y.value), z: Number(z.value) }));
    const { ok, r } = await this.actions.send('Save anchors', 'PUT', '/api/v1/anchors', { anchors });
    if (!ok) return;
    this.actions.report('Save anchors', true, `${r.anchors.length} anchors stored`);
    document.activeElement.blur?.();
    this.onChanged();
  }

  #pointRow(p) {
    const tr = el('tr', { 'data-point': String(p.id) });
    const name = el('input', { type: 'text', value: p.name, 'aria-label': `point ${p.id} name`, maxlength: '64', required: '', size: '6' });
    tr.append(el('th', { scope: 'row' }, String(p.id)), el('td'), el('td'), el('td'), el('td'), el('td'));
    tr.cells[1].append(name);
    ['x', 'y', 'z'].forEach((k, i) => tr.cells[i + 2].append(numberInput(p[k], `point ${p.id} ${k} (m)`)));
    const save = el('button', { type: 'button', class: 'small-btn' }, 'Save');
    const del = el('button', { type: 'button', class: 'small-btn danger' }, 'Delete');
    save.addEventListener('click', () => this.savePoint(p.id, tr));
    del.addEventListener('click', () => this.confirmDeletePoint(p));
    tr.cells[5].append(save, ' ', del);
    this.el.pointsBody.append(tr);
  }

  // The body of a point's fields, or null when one is empty or no number (marked beside it).
  #pointBody(action, inputs) {
    const [name, ...xyz] = inputs;
    const bad = checkFields([[name, textCheck('a name')], ...xyz.map((i) => [i, numberCheck({ unit: 'm' })])]);
    if (bad) { this.actions.refuse(action, `fill in the field${bad > 1 ? 's' : ''} marked; nothing was saved`); return null; }
    const [x, y, z] = xyz.map((i) => Number(i.value));
    return { name: name.value.trim(), x, y, z };
  }

  async savePoint(id, tr) {
    const body = this.#pointBody(`Save point ${id}`, [...tr.querySelectorAll('input')]);
    if (!body) return;
    const { ok, r } = await this.actions.send(`Save point ${id}`, 'PUT', `/api/v1/reference-points/${id}`, body);
    if (!ok) return;
    this.actions.report(`Save point ${id}`, true, `${r.name} at (${r.x}, ${r.y}, ${r.z}) m`);
    document.activeElement.blur?.();
    this.onChanged();
  }

  // Deleting takes effect on the server at once (unlike removing an anchor row, which only
  // changes the table until Save anchors), so the page asks first, naming the point as stored.
  async confirmDeletePoint(p) {
    const yes = await askToConfirm(this.el.confirmDialog, {
      title: `Delete reference point ${p.id} "${p.name}"?`,
      text: `Point ${p.id} "${p.name}" at (${p.x}, ${p.y}, ${p.z}) m is removed from the reference points ` +
        'and from the plan. The statistics already gathered at it stay.',
      confirmLabel: 'Delete point',
    });
    if (!yes) { this.actions.refuse(`Delete point ${p.id}`, 'not confirmed; nothing changed'); return; }
    await this.deletePoint(p.id);
  }

  async deletePoint(id) {
    const { ok } = await this.actions.send(`Delete point ${id}`, 'DELETE', `/api/v1/reference-points/${id}`);
    if (!ok) return;
    this.actions.report(`Delete point ${id}`, true, 'deleted (its statistics stay)');
    // The focus is back on this row's Delete button; setGeometry keeps a table holding the focus.
    document.activeElement.blur?.();
    this.onChanged();
  }

  async addPoint() {
    const body = this.#pointBody('Add point', [...this.el.newPoint.querySelectorAll('input')]);
    if (!body) return;
    const { ok, r } = await this.actions.send('Add point', 'POST', '/api/v1/reference-points', body);
    if (!ok) return;
    this.actions.report('Add point', true, `point ${r.id} "${r.name}" added at (${r.x}, ${r.y}, ${r.z}) m`);
    this.el.newPoint.reset();
    this.onChanged();
  }

  // ---- runs and arrivals -----------------------------------------------------------------------
  async startRun() {
    const name = this.el.runName.value.trim();
    if (checkFields([[this.el.runName, textCheck('a name for the run')]])) { this.actions.refuse('Start run', 'give the run a name'); return; }
    const { ok, r } = await this.actions.send('Start run', 'POST', '/api/v1/runs', { name });
    if (!ok) return;
    this.actions.report('Start run', true, `run ${r.id} "${r.name}" started`);
    this.lastStarted = r.id;
    this.onChanged();
  }

  // The server's current run (health's `run`, as the header shows it); a run this page just
  // started is current at once, before the next health poll names it (run ids only grow).
  #currentRunId() {
    const known = [this.currentRun(), this.lastStarted].filter((id) => Number.isInteger(id));
    return known.length ? { id: Math.max(...known) } : null;
  }

  async stopRun() {
    const run = this.#currentRunId();
    if (!run) { this.actions.refuse('Stop run', 'there is no run'); return; }
    const { ok, r } = await this.actions.send(`Stop run ${run.id}`, 'POST', `/api/v1/runs/${run.id}/stop`, {});
    if (!ok) return;
    this.actions.report(`Stop run ${run.id}`, true, `stopped at ${localStamp(r.stopped_ts)}`);
    this.onChanged();
  }

  async markArrival() {
    const run = this.#currentRunId();
    if (!run) { this.actions.refuse('Mark arrival', 'there is no run: start one first'); return; }
    const tag = this.el.arrivalTag.value.trim();
    const refPoint = Number(this.el.arrivalPoint.value);
    if (!tag || !Number.isInteger(refPoint)) { this.actions.refuse('Mark arrival', 'choose a tag and a reference point'); return; }
    // Empty is "now"; typed text that is no number is refused, not taken as now.
    const t = readNumber(this.el.arrivalT, { unit: 's', optional: true, min: 0 });
    if (checkFields([[this.el.arrivalT, () => t.error || '']])) { this.actions.refuse('Mark arrival', 't is no time in s: correct it or empty it for now'); return; }
    const body = { tag, ref_point: refPoint };
    if (t.value !== null) body.t = t.value;
    const { ok, r } = await this.actions.send('Mark arrival', 'POST', `/api/v1/runs/${run.id}/arrivals`, body);
    if (!ok) return;
    // Without a t the server takes the arrival as now; say so rather than "t = null s".
    this.actions.report('Mark arrival', true, `${r.tag} at point ${r.ref_point} in run ${r.run}, ${r.t === null || r.t === undefined ? 'now' : `t = ${r.t} s`}`);
  }
}
