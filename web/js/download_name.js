// File names of the dashboard's downloads, DOM-free (tested under node). Named by what they hold,
// so that several exports side by side in a downloads folder can be told apart:
//   uwbfuse-run3-T0-fused-20261224T1015+0100.csv
//   uwbfuse-zone-events-dock-to-20261224T1015+0100.csv
// with only the parts the selection has (no tag part when every tag is in it, no source part for
// both). The time is the selection's start (From, else the run's start), and its end after "-to-"
// when To is set; local time, with the zone's offset (or Z at UTC) so the name is unambiguous.

// Letters, digits, '.', '_' and '-' only: a tag may hold '/', ':' or spaces, which no file system
// takes in every position. Bounded, so a long tag cannot push the name past a file system's limit.
export function safePart(s, max = 40) {
  return String(s).replace(/[^A-Za-z0-9._-]+/g, '_').replace(/^[._]+/, '').slice(0, max);
}

// ISO 8601 basic format to the minute: "20261224T1015+0100", "20261224T0915Z". `offsetMin` is the
// zone's offset east of UTC in minutes at that instant (the browser's zone unless given).
export function fileStamp(ms, offsetMin = -new Date(ms).getTimezoneOffset()) {
  const d = new Date(ms + offsetMin * 60000); // its UTC fields are the local wall clock
  const p = (n) => String(n).padStart(2, '0');
  const zone = offsetMin === 0 ? 'Z'
    : `${offsetMin < 0 ? '-' : '+'}${p(Math.floor(Math.abs(offsetMin) / 60))}${p(Math.abs(offsetMin) % 60)}`;
  return `${d.getUTCFullYear()}${p(d.getUTCMonth() + 1)}${p(d.getUTCDate())}T${p(d.getUTCHours())}${p(d.getUTCMinutes())}${zone}`;
}

// filter: {run, tag, source, from, to} as sent to /fixes.csv (from/to epoch ms); runStart: the
// run's started_ts (epoch ms) when known. `offset(ms)` gives the zone offset, for tests.
export function fixesCsvName(filter, { runStart = null, ext = 'csv', offset } = {}) {
  const parts = ['uwbfuse'];
  if (filter.run) parts.push(`run${safePart(filter.run)}`);
  if (filter.tag) parts.push(safePart(filter.tag) || 'tag');
  if (filter.source) parts.push(safePart(filter.source));
  const start = Number.isFinite(filter.from) ? filter.from : Number.isFinite(runStart) ? runStart : null;
  return named(parts, start, filter.to, { ext, offset });
}

// filter: {zone, tag, from, to} as sent to /zone-events.csv: "zone-events", then the zone (none:
// every zone) and the tag, then the times as for fixes.
export function zoneEventsCsvName(filter, { ext = 'csv', offset } = {}) {
  const parts = ['uwbfuse', 'zone-events'];
  if (filter.zone) parts.push(safePart(filter.zone) || 'zone');
  if (filter.tag) parts.push(safePart(filter.tag) || 'tag');
  return named(parts, Number.isFinite(filter.from) ? filter.from : null, filter.to, { ext, offset });
}

function named(parts, start, end, { ext, offset }) {
  const stamp = (ms) => (offset ? fileStamp(ms, offset(ms)) : fileStamp(ms));
  const all = [...parts];
  if (start !== null) all.push(stamp(start));
  if (Number.isFinite(end)) all.push('to', stamp(end));
  return `${all.join('-')}.${ext}`;
}
