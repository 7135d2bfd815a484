// The "last fix" table: per tag and source, the latest position in metres and its age.
// Rebuilt at most a few times per second (the stream can bring thousands of fixes per second).

import { metres, seconds, cmWithUnit, DASH } from './format.js';
import { SOURCES } from './fix_state.js';
import { STALE_AFTER_S } from './plan_view.js';

const SOURCE_LABEL = { uwb: 'UWB-only', fused: 'EKF fused' };

export class FixTable {
  constructor(table, fixState) {
    this.table = table;
    this.state = fixState;
    this.rows = new Map(); // "tag/source" -> { row, cells }
    this.shownVersion = -1;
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
    r = { row, cells };
    this.rows.set(key, r);
    return r;
  }

  // Called on a timer: positions change only when the state did, ages every call.
  refresh() {
    const now = Date.now();
    const changed = this.shownVersion !== this.state.version;
    this.shownVersion = this.state.version;
    for (const [tag, entry] of this.state.tags) {
      for (const s of SOURCES) {
        const track = entry[s];
        if (!track) continue;
        const { cells } = this.#row(tag, s);
        const f = track.last;
        if (changed) {
          cells.x.textContent = metres(f.x);
          cells.y.textContent = metres(f.y);
          cells.err.textContent = f.err === null ? DASH : cmWithUnit(f.err, 1);
        }
        // Age from the server's wall-clock stamp when there is one (a resynced fix can be old).
        const made = f.ts !== null ? f.ts : track.receivedAt;
        const ageText = seconds(Math.max(0, (now - made) / 1000));
        // Stale by the same rule as the plan view: nothing received for STALE_AFTER_S.
        const stale = (now - track.receivedAt) / 1000 > STALE_AFTER_S;
        const text = stale ? `${ageText} (stale)` : ageText;
        if (cells.age.textContent !== text) cells.age.textContent = text;
        const { row } = this.#row(tag, s);
        if (row.classList.contains('stale') !== stale) row.classList.toggle('stale', stale);
      }
    }
    this.table.classList.toggle('is-empty', this.rows.size === 0);
  }
}
