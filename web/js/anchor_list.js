// The anchor list: per anchor its range rate, the share of its ranges the filters rejected (NLOS,
// outliers), when it last ranged, and its configured position beside the last survey's (the
// rows: list_rows.js).

import { anchorRows, nextRates } from './list_rows.js';
import { seconds, fixed, cmWithUnit, count, percent, DASH } from './format.js';
import { KeyedTable } from './keyed_table.js';

const COLUMNS = [
  { key: 'id', header: true }, { key: 'rate', className: 'num' }, { key: 'ranges', className: 'num' },
  { key: 'rejected', className: 'num' }, { key: 'seen', className: 'num' }, { key: 'configured' },
  { key: 'surveyed' }, { key: 'difference', className: 'num' },
];

const xyz = (p) => (p ? `${fixed(p.x, 3)}, ${fixed(p.y, 3)}, ${fixed(p.z, 3)}` : DASH);

export class AnchorList {
  // el: {body}; ageOfTs: server epoch ms -> s ago
  constructor(el, { ageOfTs }) {
    this.el = el;
    this.ageOfTs = ageOfTs;
    this.anchors = [];
    this.tracking = null;
    this.rates = new Map();
    this.survey = null;
    this.table = new KeyedTable(el.body, COLUMNS);
    this.shown = [];
  }

  setAnchors(anchors) { this.anchors = anchors || []; }
  setSurvey(body) { this.survey = body; }

  setTracking(body) {
    ({ rates: this.rates, tracking: this.tracking } = nextRates(this.tracking, body, this.rates));
  }

  refresh() {
    const rows = anchorRows(this.anchors, { tracking: this.tracking, rates: this.rates, survey: this.survey, ageOfTs: this.ageOfTs });
    this.shown = rows;
    this.table.update(rows.map((r) => ({
      key: r.id,
      data: { anchor: r.id, inSet: String(r.inSet) },
      cells: {
        id: r.inSet ? r.id : `${r.id} (replaced)`,
        rate: r.rate === null ? DASH : `${fixed(r.rate, 1)} ranges/s`,
        ranges: r.ranges === null ? DASH : count(r.ranges),
        rejected: percent(r.rejectedShare),
        seen: r.lastSeenS === null ? 'never' : `${seconds(r.lastSeenS)} ago`,
        configured: xyz(r.configured),
        surveyed: r.surveyed ? xyz(r.surveyed) : 'not surveyed',
        difference: r.differenceM === null ? DASH : cmWithUnit(r.differenceM, 1),
      },
    })));
  }

  snapshot() { return this.shown.map((r) => ({ ...r })); }
}
