// The "last fix" table: per tag and source, the latest position in metres and its age.
// Rebuilt at most a few times per second (the stream can bring thousands of fixes per second),
// and then only the rows on screen (an IntersectionObserver tells which), only the cells whose
// text changed: with 100 tags, rewriting 200 rows 4 times a second cost a frame each time.
// A row that scrolls into view is brought up to date at once.

import { metres, seconds, cmWithUnit, DASH } from './format.js';
import { SOURCES } from './fix_state.js';
import { STALE_AFTER_S } from './plan_view.js';

const SOURCE_LABEL = { uwb: 'UWB-only', fused: 'EKF fused' };

export class FixTable {
  constructor(table, fixState) {
    this.table = table;
    this.state = fixState;
    this.rows = new Map(); // "tag/source" -> { row, cells, text: {field: shown text}, onScreen }
    this.byRow = new Map(); // row element -> the same
    this.observer = typeof IntersectionObserver === 'function'
      ? new IntersectionObserver((entries) => {
        let appeared = false;
        for (const e of entries) {
          const r = this.byRow.get(e.target);
          if (!r) continue;
          if (e.isIntersecting && !r.onScreen) appeared = true;
          r.onScreen = e.isIntersecting;
        }
        if (appeared) this.refresh();
      }, { rootMargin: '200px 0px' })
      : null;
  }

  #row(tag, source) {
    const key = `${tag}/${source}`;
    let r = this.rows.get(key);
    if (r) return r;
    const row = document.createElement('tr');
    row.dataset.tag = tag;
    row.dataset.source = source;
    const th = document.createElement('th');
    th.scope = 'row';
    th.textContent = tag;
    const src = document.createElement('td');
    src.className = 'src';
    src.innerHTML = `<span class="swatch swatch-${source}" aria-hidden="true"></span>`;
    src.append(SOURCE_LABEL[source]);
    const cells = {};
    row.append(th, src);
    for (const f of ['x', 'y', 'err', 'age']) {
      const td = document.createElement('td');
      td.dataset.field = f;
      td.className = 'num';
      cells[f] = td;
      row.append(td);
    }
    this.table.tBodies[0].append(row);
    r = { row, cells, text: {}, onScreen: this.observer === null };
    this.rows.set(key, r);
    this.byRow.set(row, r);
    if (this.observer) this.observer.observe(row);
    return r;
  }

  // Called on a timer (and when rows come into view): positions, errors, ages and staleness.
  refresh() {
    const now = Date.now();
    for (const [tag, entry] of this.state.tags) {
      for (const s of SOURCES) {
        const track = entry[s];
        if (!track) continue;
        const r = this.#row(tag, s);
        if (!r.onScreen) continue;
        const f = track.last;
        // Age from the server's wall-clock stamp when there is one (a resynced fix can be old).
        const made = f.ts !== null ? f.ts : track.receivedAt;
        const ageText = seconds(Math.max(0, (now - made) / 1000));
        // Stale by the same rule as the plan view: nothing received for STALE_AFTER_S.
        const stale = (now - track.receivedAt) / 1000 > STALE_AFTER_S;
        this.#set(r, 'x', metres(f.x));
        this.#set(r, 'y', metres(f.y));
        this.#set(r, 'err', f.err === null ? DASH : cmWithUnit(f.err, 1));
        this.#set(r, 'age', stale ? `${ageText} (stale)` : ageText);
        if (r.stale !== stale) { r.stale = stale; r.row.classList.toggle('stale', stale); }
      }
    }
    const empty = this.rows.size === 0;
    if (this.empty !== empty) { this.empty = empty; this.table.classList.toggle('is-empty', empty); }
  }

  #set(r, field, text) {
    if (r.text[field] === text) return;
    r.text[field] = text;
    r.cells[field].textContent = text;
  }
}
