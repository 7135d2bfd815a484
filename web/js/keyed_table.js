// A table body kept in step with a list of rows by key: rows are made once, reordered only when
// the order changes, and a cell's text is written only when it changed (every write re-lays out
// the page; the lists are refreshed every second).

export class KeyedTable {
  // columns: [{key, className?, header?: boolean}] in order; a header column is a <th scope=row>.
  constructor(tbody, columns) {
    this.tbody = tbody;
    this.columns = columns;
    this.rows = new Map(); // key -> {tr, cells: {column key: td}}
    this.order = [];
  }

  // rows: [{key, cells: {column key: text}, data: {attribute: value}}], in display order.
  update(rows) {
    const keep = new Set(rows.map((r) => r.key));
    for (const [key, r] of this.rows) if (!keep.has(key)) { r.tr.remove(); this.rows.delete(key); }
    for (const row of rows) {
      let r = this.rows.get(row.key);
      if (!r) {
        const tr = document.createElement('tr');
        const cells = {};
        for (const c of this.columns) {
          const td = document.createElement(c.header ? 'th' : 'td');
          if (c.header) td.scope = 'row';
          if (c.className) td.className = c.className;
          td.dataset.field = c.key;
          cells[c.key] = td;
          tr.append(td);
        }
        r = { tr, cells };
        this.rows.set(row.key, r);
      }
      for (const c of this.columns) {
        const text = row.cells[c.key] ?? '';
        if (r.cells[c.key].textContent !== text) r.cells[c.key].textContent = text;
      }
      for (const [k, v] of Object.entries(row.data || {})) if (r.tr.dataset[k] !== v) r.tr.dataset[k] = v;
    }
    const order = rows.map((r) => r.key);
    if (order.length !== this.order.length || order.some((k, i) => k !== this.order[i])) {
      this.tbody.replaceChildren(...order.map((k) => this.rows.get(k).tr));
      this.order = order;
    }
  }
}
