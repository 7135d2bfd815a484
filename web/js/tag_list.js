// The tag list: one row per tag with when it was last seen, its fix rate, quality, source, speed,
// the estimated common range offset, the share of its ranges the filter rejected and its zone;
// a search box and quality / source filters (the rows and filters: list_rows.js).

import { tagRows, filterTagRows } from './list_rows.js';
import { RateMeter } from './rate_meter.js';
import { seconds, fixed, cmWithUnit, count, percent, DASH } from './format.js';
import { KeyedTable } from './keyed_table.js';
import { MAX_TAGS } from './fix_state.js';

const COLUMNS = [
  { key: 'tag', header: true }, { key: 'seen', className: 'num' }, { key: 'rate', className: 'num' },
  { key: 'quality' }, { key: 'source' }, { key: 'speed', className: 'num' }, { key: 'offset', className: 'num' },
  { key: 'rejected', className: 'num' }, { key: 'zone' },
];

export class TagList {
  // el: {body, search, quality, source, summary}; state: FixState; ageOf: track -> s;
  // zonesOf: tag -> [{id, name}] of the zones it is in now
  constructor(el, state, { ageOf, staleAfterS, zonesOf }) {
    this.el = el;
    this.state = state;
    this.ageOf = ageOf;
    this.zonesOf = zonesOf;
    this.staleAfterS = staleAfterS;
    this.tracking = null;
    this.rates = new Map(); // tag -> RateMeter (at most MAX_TAGS, like the state)
    this.table = new KeyedTable(el.body, COLUMNS);
    this.shown = [];
    for (const input of [el.search, el.quality, el.source]) input.addEventListener('input', () => this.refresh());
  }

  countFix(tag) {
    let m = this.rates.get(tag);
    if (!m) {
      if (this.rates.size >= MAX_TAGS) return;
      m = new RateMeter();
      this.rates.set(tag, m);
    }
    m.tick();
  }

  setTracking(body) { this.tracking = body; }

  refresh() {
    const rows = tagRows(this.state.tags, {
      ageOf: this.ageOf, staleAfterS: this.staleAfterS, tracking: this.tracking, zonesOf: this.zonesOf,
      rateOf: (tag) => (this.rates.has(tag) ? this.rates.get(tag).perSecond() : null),
    });
    const shown = filterTagRows(rows, { search: this.el.search.value, quality: this.el.quality.value, source: this.el.source.value });
    this.shown = shown;
    this.table.update(shown.map((r) => ({
      key: r.tag,
      data: { tag: r.tag, quality: r.stale ? 'stale' : r.quality, source: r.source },
      cells: {
        tag: r.tag,
        seen: `${seconds(r.ageS)} ago${r.stale ? ' (stale)' : ''}`,
        rate: r.rate === null ? DASH : `${fixed(r.rate, 1)} fixes/s`,
        quality: r.quality,
        source: r.sourceText,
        speed: r.speed === null ? DASH : `${fixed(r.speed, 2)} m/s`,
        offset: r.offsetM === null ? DASH : `${cmWithUnit(r.offsetM, 1)} \u00b1 ${cmWithUnit(r.offsetSigmaM, 1)}`,
        rejected: percent(r.rejectedShare),
        zone: r.zones.length ? r.zones.join(', ') : DASH,
      },
    })));
    const tags = (n) => `${count(n)} tag${n === 1 ? '' : 's'}`;
    const text = rows.length === shown.length ? tags(rows.length)
      : `${count(shown.length)} of ${tags(rows.length)} match`;
    if (this.el.summary.textContent !== text) this.el.summary.textContent = text;
  }

  snapshot() { return this.shown.map((r) => ({ ...r })); }
}
