// The "last fix" table: per tag and source, the latest position in metres (z with its 1-sigma),
// its quality (ok, degraded, reinit: the row carries it as data-quality for the style) and its age.
// Updated on a timer (main.js, once a second: the stream can bring thousands of fixes a second),
// and then only the rows on screen and only the cells whose text changed: with 100 tags,
// rewriting 200 rows 4 times a second re-laid out the page and cost a frame each time.

import { metres, seconds, cmWithUnit, heightWithSigma, DASH } from './format.js';
import { SOURCES } from './fix_state.js';
import { STALE_AFTER_S } from './plan_view.js';

const SOURCE_LABEL = { uwb: 'UWB-only', fused: 'EKF fused' };

export class FixTable {
  // ageOf: track -> s since its last fix was made (the page's one age clock, server_clock.js).
  constructor(table, fixState, ageOf) {
    this.table = table;
    this.state = fixState;
    this.ageOf = ageOf;
    this.rows = new Map(); // "tag/source" -> { row, cells, text: {field: shown text}, index }
    // Only rows on screen (or near it) are updated. Rows are all one height, so the rows in view
    // follow from the table's position: one layout read per refresh (an IntersectionObserver per
    // row cost about a millisecond every frame). Scrolling brings the rows coming into view up to date.
    this.order = []; // entries of rows in DOM order
    this.scrollPending = false;
    addEventListener('scroll', () => {
      if (this.scrollPending) return;
      this.scrollPending = true;
      requestAnimationFrame(() => { this.scrollPending = false; this.refresh(); });
    }, { passive: true });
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
    const quality = document.createElement('td');
    quality.dataset.field = 'quality';
    const cells = { quality };
    row.append(th, src, quality);
    for (const f of ['x', 'y', 'z', 'err', 'age']) {
      const td = document.createElement('td');
      td.dataset.field = f;
      td.className = 'num';
      cells[f] = td;
      row.append(td);
    }
    this.table.tBodies[0].append(row);
    r = { row, cells, text: {}, index: this.order.length };
    this.rows.set(key, r);
    this.order.push(r);
    return r;
  }

  // Called on a timer (and after scrolling): positions, errors, ages and staleness.
  refresh() {
    const [first, last] = this.#rowsInView();
    for (const [tag, entry] of this.state.tags) {
      for (const s of SOURCES) {
        const track = entry[s];
        if (!track) continue;
        const r = this.#row(tag, s);
        if (r.index < first || r.index > last) continue;
        const f = track.last;
        // The same age and stale rule as the plan's hover and markers (one clock for the page).
        const age = this.ageOf(track);
        const ageText = seconds(age);
        const stale = age > STALE_AFTER_S;
        this.#set(r, 'quality', f.quality);
        if (r.row.dataset.quality !== f.quality) r.row.dataset.quality = f.quality;
        this.#set(r, 'x', metres(f.x));
        this.#set(r, 'y', metres(f.y));
        this.#set(r, 'z', heightWithSigma(f.z, f.szz));
        this.#set(r, 'err', f.err === null ? DASH : cmWithUnit(f.err, 1));
        this.#set(r, 'age', stale ? `${ageText} (stale)` : ageText);
        if (r.stale !== stale) { r.stale = stale; r.row.classList.toggle('stale', stale); }
      }
    }
    const empty = this.rows.size === 0;
    if (this.empty !== empty) { this.empty = empty; this.table.classList.toggle('is-empty', empty); }
  }

  // Index range of the rows on screen, with a screen's height of margin either side.
  #rowsInView() {
    const body = this.table.tBodies[0];
    if (this.order.length === 0) return [0, Infinity];
    const box = body.getBoundingClientRect();
    const rowH = box.height / this.order.length;
    if (!(rowH > 0)) return [0, -1]; // not displayed
    const h = window.innerHeight;
    return [Math.floor((-h - box.top) / rowH), Math.ceil((2 * h - box.top) / rowH)];
  }

  #set(r, field, text) {
    if (r.text[field] === text) return;
    r.text[field] = text;
    r.cells[field].textContent = text;
  }
}
