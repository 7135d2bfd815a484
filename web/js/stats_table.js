// The error tables, like the paper's: overall per source, and per reference point.
// Fed the /api/v1/stats body; values arrive in metres and are shown in centimetres.

import { cmFromMetres, count, percentChange, metres, DASH } from './format.js';
import { SOURCES } from './fix_state.js';

const OVERALL_STATS = ['n', 'mean', 'max', 'rmse', 'cep95'];
const POINT_STATS = ['n', 'mean', 'max'];

function statText(stat, key) {
  if (!stat) return DASH;
  return key === 'n' ? count(stat.n) : cmFromMetres(stat[key]);
}

// Writes only a changed text: the tables are updated every second, and a write re-lays out the
// page even when the text is the same.
function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

function cell(tag, text, attrs = {}) {
  const el = document.createElement(tag);
  el.textContent = text;
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  return el;
}

export class StatsTables {
  constructor({ overall, points, comparison, runLabel }) {
    this.overall = overall;       // <table id="stats-table"> with rows tr[data-source]
    this.points = points;         // <table id="points-table">
    this.comparison = comparison; // element for the "fused vs UWB" line
    this.runLabel = runLabel;
    this.pointRows = new Map();   // ref_point id -> <tr>
  }

  update(body) {
    const overall = (body && body.overall) || {};
    for (const s of SOURCES) {
      const row = this.overall.querySelector(`tbody tr[data-source="${s}"]`);
      if (!row) continue;
      for (const k of OVERALL_STATS) {
        const td = row.querySelector(`td[data-stat="${k}"]`);
        if (td) setText(td, statText(overall[s], k));
      }
    }
    const u = overall.uwb, f = overall.fused;
    setText(this.comparison, u && f
      ? `EKF vs UWB-only: mean ${percentChange(u.mean, f.mean)}, max ${percentChange(u.max, f.max)}`
      : 'EKF vs UWB-only: waiting for fixes at the reference points');
    setText(this.runLabel, body && body.run != null ? `run ${body.run}` : '');
    this.#updatePoints(Array.isArray(body && body.points) ? body.points : []);
  }

  #updatePoints(points) {
    const tbody = this.points.tBodies[0];
    const seen = new Set();
    for (const p of points) {
      if (p == null || p.ref_point == null) continue;
      const id = String(p.ref_point);
      seen.add(id);
      let row = this.pointRows.get(id);
      if (!row) {
        row = document.createElement('tr');
        row.dataset.refPoint = id;
        row.append(cell('th', '', { scope: 'row', 'data-field': 'name' }),
          cell('td', '', { 'data-field': 'pos' }));
        for (const s of SOURCES)
          for (const k of POINT_STATS) row.append(cell('td', '', { 'data-source': s, 'data-stat': k }));
        this.pointRows.set(id, row);
      }
      tbody.append(row); // (re)appending keeps the server's path order
      setText(row.querySelector('[data-field="name"]'), p.name || `P${id}`);
      setText(row.querySelector('[data-field="pos"]'), `(${metres(p.x, 2).replace(' m', '')}, ${metres(p.y, 2)})`);
      for (const s of SOURCES)
        for (const k of POINT_STATS) setText(row.querySelector(`td[data-source="${s}"][data-stat="${k}"]`), statText(p[s], k));
    }
    for (const [id, row] of this.pointRows) {
      if (!seen.has(id)) { row.remove(); this.pointRows.delete(id); }
    }
    this.points.classList.toggle('is-empty', this.pointRows.size === 0);
  }
}
