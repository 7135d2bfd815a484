// "Survey anchors" in the administration panel (docs/dashboard.md, docs/commissioning.md "Live
// survey"): start a live survey of the sources' anchor-to-anchor ranges, follow its progress,
// read the surveyed layout beside the configured one, apply it (after a confirmation), and list
// and restore the anchor layout versions. Mutating actions need the tab's admin token; a refusal
// says why and what to do, like the other administration actions (admin_view.js).

import { localStamp, zoneName } from './time_zone.js';
import { requestJson, storedToken } from './api.js';
import { ActionReport } from './action_report.js';
import { checkFields, readNumber } from './field_check.js';
import { cmFromMetres, count, fixed, seconds, DASH } from './format.js';

const POLL_MS = 1000;
const RUNNING = new Set(['collecting', 'solving']);

function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function row(cells, head = false) {
  const tr = el('tr');
  cells.forEach((c, i) => tr.append(el(head ? 'th' : (i === 0 ? 'th' : 'td'), head ? { scope: 'col' } : (i === 0 ? { scope: 'row' } : {}), c)));
  return tr;
}

function table(id, caption, header, rows) {
  const t = el('table', { class: 'data', id });
  t.append(el('caption', {}, caption));
  t.createTHead().append(row(header, true));
  const body = t.createTBody();
  for (const r of rows) body.append(row(r));
  const wrap = el('div', { class: 'table-wrap' });
  wrap.append(t);
  return wrap;
}

// "12.3 ± 0.4" of metres shown in metres with millimetres.
const withSigma = (v, s) => `${fixed(v, 3)} ± ${fixed(s, 3)}`;

export class SurveyView {
  // el: {duration, bias, start, cancel, progress, progressText, status, result, apply, versions}
  // onApplied: after an apply or a restore changed the anchors.
  constructor(el, { onApplied = () => {} } = {}) {
    this.el = el;
    this.onApplied = onApplied;
    this.state = null;    // the last GET /api/v1/survey
    this.actions = new ActionReport(el.status);
    this.log = this.actions.log;  // outcomes, newest last (tests read it)
    this.timer = null;
    el.start.addEventListener('click', () => this.start());
    el.cancel.addEventListener('click', () => this.cancel());
    el.apply.addEventListener('click', () => this.apply());
    this.refresh();
    this.refreshVersions();
  }


  async start() {
    const { value: duration, error } = readNumber(this.el.duration, { unit: 's', min: 1, max: 3600 });
    if (checkFields([[this.el.duration, () => error || '']])) {
      this.actions.refuse('Start survey', 'the duration must be from 1 to 3600 s');
      return;
    }
    const { ok, r } = await this.actions.send('Start survey', 'POST', '/api/v1/survey', { duration_s: duration, bias: this.el.bias.checked });
    if (!ok) return;
    this.actions.report('Start survey', true, `collecting anchor-to-anchor ranges for ${seconds(duration)}`);
    this.#show(r);
  }

  async cancel() {
    const { ok, r } = await this.actions.send('Cancel survey', 'DELETE', '/api/v1/survey');
    if (!ok) return;
    this.actions.report('Cancel survey', true, 'cancelled');
    this.#show(r);
  }

  async apply() {
    const n = this.state?.result?.anchors?.length ?? 0;
    if (!window.confirm(`Replace the configured anchors with the ${n} surveyed ones? The current layout is kept as a version you can restore.`)) {
      this.actions.refuse('Apply survey', 'not confirmed; nothing changed');
      return;
    }
    const { ok, r } = await this.actions.send('Apply survey', 'POST', '/api/v1/survey/apply');
    if (!ok) return;
    this.actions.report('Apply survey', true, `${r.anchors.length} anchors stored${r.kept_version ? `; the previous layout is version ${r.kept_version}` : ''}`);
    this.onApplied();
    await this.refresh();
    await this.refreshVersions();
  }

  async restore(id) {
    if (!window.confirm(`Restore anchor layout version ${id}? The current layout is kept as a version.`)) return;
    const { ok, r } = await this.actions.send(`Restore version ${id}`, 'POST', `/api/v1/anchors/versions/${id}/restore`);
    if (!ok) return;
    this.actions.report(`Restore version ${id}`, true, `${r.anchors.length} anchors stored${r.kept_version ? `; the replaced layout is version ${r.kept_version}` : ''}`);
    this.onApplied();
    await this.refreshVersions();
  }

  async refresh() {
    clearTimeout(this.timer);
    try {
      this.#show(await requestJson('GET', '/api/v1/survey', { token: storedToken() }));
    } catch (e) {
      this.el.progressText.textContent = `survey state unavailable: ${e.message}`;
    }
  }

  #show(s) {
    this.state = s;
    const running = RUNNING.has(s.state);
    this.el.progress.value = s.progress ?? 0;
    this.el.progress.dataset.state = s.state;
    const parts = [s.state];
    if (s.state !== 'idle') {
      parts.push(`${seconds(s.measured_s)} of ${seconds(s.duration_s)} of ranges`, `${seconds(s.elapsed_s)} elapsed`,
        `${count(s.ranges)} ranges`, `${(s.pairs || []).length} pairs`);
      if (s.dropped?.over_cap) parts.push(`${count(s.dropped.over_cap)} over the cap`);
    }
    this.el.progressText.textContent = parts.join(' \u00b7 ');
    this.el.cancel.disabled = !running;
    this.el.start.disabled = running;
    this.#renderResult(s);
    if (running) this.timer = setTimeout(() => this.refresh(), POLL_MS);
  }

  #renderResult(s) {
    const box = this.el.result;
    box.replaceChildren();
    const r = s.result;
    this.el.apply.hidden = !(s.state === 'done' && r && r.ok && !s.applied);
    if (s.state === 'failed' || s.state === 'cancelled') {
      box.append(el('p', { class: 'notice inline', 'data-verdict': s.state }, `Survey ${s.state}: ${s.message}`));
    }
    if (!r) return;
    if (r.ok) {
      const frame = r.frame === 'configured'
        ? `In the configured frame (rigid fit over ${r.frame_fit.anchors} anchors: rms ${cmFromMetres(r.frame_fit.rms_m, 1)} cm, rotation ${fixed(r.frame_fit.rotation_deg, 2)}°${r.frame_fit.reflected ? ', reflected' : ''}).`
        : `In the survey's own frame (${r.frame_note}).`;
      const bias = r.bias_estimated ? `Common range bias ${cmFromMetres(r.bias_m, 1)} ± ${cmFromMetres(r.bias_sigma_m, 1)} cm` : 'Common range bias not estimated';
      box.append(el('p', { class: 'small', id: 'survey-summary' }, `${frame} ${bias}; rms pair residual ${cmFromMetres(r.rms_residual_m, 1)} cm.${s.applied ? ' Applied.' : ''}`));
      box.append(table('survey-anchors', 'Surveyed beside configured anchors',
        ['anchor', 'x ± σ (m)', 'y ± σ (m)', 'z ± σ (m)', 'z from', 'configured x, y, z (m)', 'Δx (cm)', 'Δy (cm)', 'Δz (cm)', '|Δ| (cm)'],
        r.anchors.map((a) => [a.id, withSigma(a.x, a.sigma_m.x), withSigma(a.y, a.sigma_m.y), withSigma(a.z, a.sigma_m.z), a.z_from,
          a.configured ? `${fixed(a.configured.x, 3)}, ${fixed(a.configured.y, 3)}, ${fixed(a.configured.z, 3)}` : 'not configured',
          cmFromMetres(a.difference_m?.x, 1), cmFromMetres(a.difference_m?.y, 1), cmFromMetres(a.difference_m?.z, 1),
          cmFromMetres(a.difference_m?.total, 1)])));
      if (r.not_surveyed.length) {
        box.append(el('p', { class: 'small' }, `Not heard in the survey: ${r.not_surveyed.join(', ')} (${r.apply_keeps_not_surveyed ? 'an apply keeps them where they are' : 'an apply drops them: the frames differ'}).`));
      }
    } else {
      box.append(el('p', { class: 'notice inline', 'data-verdict': 'not-determined' }, `The ranges do not determine the layout: ${r.verdict}`));
    }
    box.append(table('survey-pairs', 'Pairs', ['pair', 'samples', 'median (m)', 'σ (cm)', 'fitted (m)', 'residual (cm)', 'weight'],
      r.pairs.map((p) => [`${p.from}-${p.to}`, count(p.count), fixed(p.median_m, 3), cmFromMetres(p.sigma_m, 1),
        fixed(p.fitted_m, 3), cmFromMetres(p.residual_m, 1), p.used ? fixed(p.weight, 2) : 'not used (too few samples)'])));
    if (r.warnings.length) {
      const ul = el('ul', { class: 'small', id: 'survey-warnings' });
      for (const w of r.warnings) ul.append(el('li', {}, `Warning: ${w}`));
      box.append(ul);
    }
  }

  async refreshVersions() {
    let v;
    try {
      v = await requestJson('GET', '/api/v1/anchors/versions', { token: storedToken() });
    } catch (e) {
      this.el.versions.replaceChildren(el('p', { class: 'small muted' }, `versions unavailable: ${e.message}`));
      return;
    }
    const box = this.el.versions;
    box.replaceChildren();
    if (!v.versions.length) {
      box.append(el('p', { class: 'small muted' }, 'No earlier layouts yet: every replaced layout is kept here (the newest ' + v.max_versions + ').'));
      return;
    }
    const wrap = table('anchor-versions', `Earlier anchor layouts (the newest ${v.max_versions} are kept)`,
      ['version', `replaced at (${zoneName()})`, 'replaced by', 'anchors (x, y, z in m)', ''],
      v.versions.map((x) => [String(x.id), localStamp(x.ts).replace(` ${zoneName()}`, ''), x.reason,
        x.anchors.map((a) => `${a.id} (${fixed(a.x, 2)}, ${fixed(a.y, 2)}, ${fixed(a.z, 2)})`).join(' ') || DASH, '']));
    const rows = wrap.querySelector('tbody').rows;
    v.versions.forEach((x, i) => {
      const b = el('button', { type: 'button', class: 'small-btn', 'data-version': String(x.id) }, 'Restore');
      b.addEventListener('click', () => this.restore(x.id));
      rows[i].cells[4].append(b);
    });
    box.append(wrap);
  }
}
