// The antenna-delay wizard (docs/dashboard.md, "Calibrate antenna delays"): pick a tag and a
// reference point, "Stand T0 on P1 and press Start", watch the progress (seconds, ranges), read
// the result (the tag's delay in cm and DW1000 ticks with its 1-sigma, each anchor's residual
// bias in cm, the verdict in words) and Apply it (admin). Also shows the delays in force.
// Server side: POST/GET /api/v1/calibration/tag-delay, POST .../apply, GET /api/v1/antenna-delays.

import { requestJson, storedToken } from './api.js';
import { checkFields, numberCheck, textCheck } from './field_check.js';

const POLL_MS = 500;

function cell(tr, text) {
  const td = document.createElement('td');
  td.textContent = text;
  tr.appendChild(td);
}

const signed = (v, digits = 1) => `${v >= 0 ? '+' : '\u2212'}${Math.abs(v).toFixed(digits)}`;

// "+25.2 cm (+53.8 ticks) ± 0.4 cm (0.9 ticks)"
export function delayText(d) {
  return `${signed(d.delta_cm)} cm (${signed(d.ticks)} ticks) \u00b1 ${d.sigma_cm.toFixed(1)} cm (${d.sigma_ticks.toFixed(1)} ticks)`;
}

// The job's progress in words.
export function progressText(s) {
  if (s.state === 'waiting') return `Waiting for ${s.tag}'s first ranges\u2026`;
  if (s.state === 'collecting')
    return `Collecting: ${s.elapsed_s.toFixed(1)} of ${s.duration_s.toFixed(0)} s, ${s.ranges} ranges` +
      (s.dropped_full ? ` (${s.dropped_full} not kept: buffer full)` : '');
  if (s.state === 'done') return `Done: ${s.ranges} ranges in ${s.elapsed_s.toFixed(1)} s.`;
  if (s.state === 'failed') return `Failed: ${s.error}`;
  return 'Stand the tag on the point, then press Start.';
}

export class DelayWizard {
  // el: {tag, point, duration, prompt, start, progress, result, resultBody, verdict, apply, status, inForceBody}
  constructor(el) {
    this.el = el;
    this.timer = null;
    this.state = null;
    el.start.addEventListener('click', () => this.start());
    el.apply.addEventListener('click', () => this.apply());
    for (const input of [el.tag, el.point]) input.addEventListener('change', () => this.#renderPrompt());
    this.#renderPrompt();
  }

  setPoints(points) {
    const sel = this.el.point;
    const keep = sel.value;
    sel.replaceChildren(...points.map((p) => new Option(`${p.name} (${p.x}, ${p.y}, ${p.z}) m`, String(p.id))));
    if (keep) sel.value = keep;
    this.#renderPrompt();
  }

  #pointName() {
    const o = this.el.point.selectedOptions[0];
    return o ? o.textContent.split(' ')[0] : 'the point';
  }

  #renderPrompt() {
    this.el.prompt.textContent = `Stand ${this.el.tag.value || 'the tag'} on ${this.#pointName()} and press Start.`;
  }

  #status(text, ok) {
    this.el.status.textContent = text;
    this.el.status.dataset.ok = ok ? 'true' : 'false';
  }

  async refreshInForce() {
    try {
      const d = await requestJson('GET', '/api/v1/antenna-delays', { token: storedToken() });
      const body = this.el.inForceBody;
      body.replaceChildren();
      for (const [kind, list] of [['anchor', d.anchors], ['tag', d.tags]])
        for (const [id, v] of Object.entries(list)) {
          const tr = document.createElement('tr');
          cell(tr, kind); cell(tr, id);
          cell(tr, signed(v.delta_cm)); cell(tr, signed(v.ticks)); cell(tr, v.sigma_cm.toFixed(1)); cell(tr, v.source);
          body.appendChild(tr);
        }
      if (!body.rows.length) {
        const tr = document.createElement('tr');
        cell(tr, 'none: every range is taken as the device reports it');
        tr.firstChild.colSpan = 6;
        body.appendChild(tr);
      }
    } catch (e) {
      this.#status(`Delays in force: ${e.message}`, false);
    }
  }

  async start() {
    if (checkFields([[this.el.tag, textCheck('the tag id')], [this.el.duration, numberCheck({ unit: 's', min: 1, max: 600 })]])) {
      this.#status('Not started: fill in the fields marked.', false);
      return;
    }
    const body = { tag: this.el.tag.value.trim(), point: Number(this.el.point.value), duration_s: Number(this.el.duration.value) };
    this.el.apply.disabled = true;
    this.el.result.hidden = true;
    try {
      this.#show(await requestJson('POST', '/api/v1/calibration/tag-delay', { token: storedToken(), body }));
      this.#status(`Started: ${body.tag} on ${this.#pointName()} for ${body.duration_s} s.`, true);
      this.#poll();
    } catch (e) {
      const advice = e.status === 401 ? ' \u2014 enter an admin token above' : e.status === 403 ? ' \u2014 this token may only read: use an admin token' : '';
      this.#status(`Start refused${e.status ? ` (HTTP ${e.status})` : ''}: ${e.message}${advice}`, false);
    }
  }

  #poll() {
    clearTimeout(this.timer);
    this.timer = setTimeout(async () => {
      try {
        const s = await requestJson('GET', '/api/v1/calibration/tag-delay', { token: storedToken() });
        this.#show(s);
        if (s.state === 'waiting' || s.state === 'collecting') this.#poll();
      } catch (e) {
        this.#status(`Progress: ${e.message}`, false);
        this.#poll();
      }
    }, POLL_MS);
  }

  #show(s) {
    this.state = s;
    this.el.progress.textContent = progressText(s);
    this.el.progress.dataset.state = s.state;
    const r = s.result;
    if (!r || !r.ok) return;
    this.el.result.hidden = false;
    this.el.delay.textContent = `${r.tag}: ${delayText(r.delay)}`;
    this.el.verdict.textContent = r.verdict;
    this.el.verdict.dataset.good = r.good ? 'true' : 'false';
    const body = this.el.resultBody;
    body.replaceChildren();
    for (const a of r.anchors) {
      const tr = document.createElement('tr');
      cell(tr, a.id);
      cell(tr, a.residual_bias_cm === null ? '\u2014' : signed(a.residual_bias_cm));
      cell(tr, String(a.count));
      body.appendChild(tr);
    }
    this.el.apply.disabled = s.state !== 'done';
  }

  async apply() {
    try {
      const d = await requestJson('POST', '/api/v1/calibration/tag-delay/apply', { token: storedToken() });
      const tag = d.applied.tag;
      this.#status(`Applied: ${tag}'s delay ${delayText(d.tags[tag])} is stored and in force.`, true);
      this.el.apply.disabled = true;
      this.refreshInForce();
    } catch (e) {
      this.#status(`Apply refused${e.status ? ` (HTTP ${e.status})` : ''}: ${e.message}`, false);
    }
  }
}
