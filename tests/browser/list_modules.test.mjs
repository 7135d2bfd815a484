// Unit tests, under node, of the DOM-free modules behind the tag and anchor lists and the page's
// one age clock and state word: list_rows.js, server_clock.js, live_state.js, health_view.js's
// out-of-date text and time_zone.js.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { tagRows, filterTagRows, rangeRates, anchorRows, nextRates, STILL_SNAPSHOT_MS } from '../../web/js/list_rows.js';
import { ServerClock } from '../../web/js/server_clock.js';
import { liveState } from '../../web/js/live_state.js';
import { healthAgeText, HEALTH_OUT_OF_DATE_S } from '../../web/js/health_view.js';
import { zoneName, localStamp } from '../../web/js/time_zone.js';
import { FixState, parseFix } from '../../web/js/fix_state.js';

const fix = (tag, source, o = {}) => parseFix({ tag, source, run: 1, t: 1, ts: 1000, x: 0, y: 0, quality: 'ok', ...o });

test('web.server_clock: ages count from the fix ts on the server clock, not from receipt', () => {
  let now = 100_000;
  const c = new ServerClock(() => now);
  // Before the server answers the clocks are taken as equal.
  assert.equal(c.ageS({ ts: 10_000 }, now), 90);
  // The server runs 5 s ahead of the page: its now_ts is 5 s over the middle of the request.
  c.observe(now + 5000, now - 100, now + 100);
  assert.equal(c.offsetMs, 5000);
  assert.equal(c.ageS({ ts: now + 5000 }, now), 0, 'a fix made at the server\'s now is 0 s old');
  assert.equal(c.ageS({ ts: now - 85_000 }, now), 90, 'a 90 s old fix received just now is 90 s old');
  assert.equal(c.ageS({ ts: null }, now - 2000), 2, 'without ts: since receipt');
  c.observe(NaN, now, now);
  assert.equal(c.offsetMs, 5000, 'a health answer without now_ts changes nothing');
  c.observe(now + 9000, now - 3000, now + 1000);
  assert.equal(c.offsetMs, 5000, 'a slower answer within the minute does not replace the kept one');
  c.observe(now + 6000, now - 20, now + 20);
  assert.equal(c.offsetMs, 6000, 'a faster one does');
  now += 61_000;
  c.observe(now + 7000, now - 500, now + 500);
  assert.equal(c.offsetMs, 7000, 'after a minute any answer replaces it');
  now += 1000;
  assert.equal(c.ageS({ ts: now + 6000 }, 0), 1, 'the offset holds as the page clock moves on');
});

test('web.live_state: live only while fresh fixes arrive; finished when the server says the run stopped', () => {
  const open = { name: 'live' };
  const running = { id: 1, stopped_ts: null };
  const stopped = { id: 1, stopped_ts: 123 };
  assert.equal(liveState({ conn: open, run: running, newestAgeS: 0.2, staleAfterS: 3 }).name, 'live');
  const fin = liveState({ conn: open, run: stopped, newestAgeS: 40, staleAfterS: 3 });
  assert.equal(fin.name, 'finished');
  assert.match(fin.text, /run finished · last fix 40 s ago/);
  assert.equal(liveState({ conn: open, run: running, newestAgeS: 90, staleAfterS: 3 }).name, 'idle',
    'a 90 s old fix (a resync after a load) is not live');
  assert.equal(liveState({ conn: open, run: running, newestAgeS: null, staleAfterS: 3 }).text, 'waiting for fixes');
  assert.equal(liveState({ conn: open, run: stopped, newestAgeS: 1, staleAfterS: 3 }).text, 'live (run stopped)');
  assert.equal(liveState({ conn: { name: 'reconnecting', retryAt: 5000 }, run: running, newestAgeS: 0, staleAfterS: 3, now: 2500 }).text,
    'reconnecting in 3 s');
});

test('web.health_view: the System panel is out of date while the server is unreachable or silent', () => {
  const at = 1_000_000;
  assert.equal(healthAgeText({ lastOkAt: at, now: at + 4000, live: true }), '');
  assert.match(healthAgeText({ lastOkAt: at, now: at + 20_000, live: false }), /^out of date: the server is unreachable; these are the values of 20 s ago/);
  assert.match(healthAgeText({ lastOkAt: at, now: at + (HEALTH_OUT_OF_DATE_S + 1) * 1000, live: true }), /no recent answer/);
  assert.match(healthAgeText({ lastOkAt: at, now: at + 1000, live: true, error: 'HTTP 500' }), /did not answer \(HTTP 500\)/);
});

test('web.time_zone: the browser zone by name, on every stamp', () => {
  const name = zoneName();
  assert.equal(name, Intl.DateTimeFormat().resolvedOptions().timeZone);
  assert.equal(zoneName('UTC'), 'UTC');
  const s = localStamp(Date.UTC(2026, 11, 24, 10, 15, 3, 120), { ms: true });
  assert.ok(s.endsWith(` ${name}`), s);
  assert.match(s, /^2026-12-2\d \d\d:\d\d:03\.120 /);
  assert.equal(localStamp(NaN), '\u2013');
});

function stateWith(fixes) {
  const st = new FixState();
  for (const f of fixes) st.accept(f);
  return st;
}

test('web.list_rows: one row per tag with age, rate, quality, source, speed, offset and rejected share', () => {
  const st = stateWith([
    fix('T10', 'fused', { vx: 3, vy: 4, ts: 9000 }), fix('T10', 'uwb', { ts: 9500 }),
    fix('T2', 'uwb', { ts: 2000, quality: 'degraded' }),
  ]);
  const ageOf = (tr) => (10_000 - tr.last.ts) / 1000;
  const tracking = { tags: [{ tag: 'T10', range_offset_m: 0.052, range_offset_sigma_m: 0.004, rejected_share: 0.125, imu_output: true }] };
  const zonesOf = (t) => (t === 'T10' ? [{ id: 'dock', name: 'Loading dock' }, { id: 'aisle-3', name: '' }] : []);
  const rows = tagRows(st.tags, { ageOf, rateOf: (t) => (t === 'T10' ? 20 : 10), tracking, staleAfterS: 3, zonesOf });
  assert.deepEqual(rows.map((r) => r.tag), ['T2', 'T10'], 'numeric order of the ids');
  const [t2, t10] = rows;
  assert.equal(t10.ageS, 0.5, 'last seen: the newer of its two sources');
  assert.equal(t10.newestSource, 'uwb');
  assert.equal(t10.speed, 5, 'speed from the fused velocity');
  assert.equal(t10.source, 'fused');
  assert.equal(t10.sourceText, 'EKF fused (UWB + IMU)');
  assert.equal(t10.offsetM, 0.052);
  assert.equal(t10.rejectedShare, 0.125);
  assert.equal(t10.rate, 20);
  assert.equal(t10.stale, false);
  assert.equal(t2.stale, true);
  assert.equal(t2.quality, 'degraded');
  assert.equal(t2.speed, null, 'no fused fix: no speed');
  assert.equal(t2.offsetM, null, 'not in tracking: no offset');
  assert.deepEqual(t2.zones, [], 'in no zone');
  assert.deepEqual(t10.zones, ['Loading dock', 'aisle-3'], 'every zone it is in, by name (the id when unnamed)');
  assert.deepEqual(tagRows(st.tags, { ageOf, rateOf: () => null, tracking: null, staleAfterS: 3 })[1].zones, [], 'no zones known');
});

test('web.list_rows: search by id and filter by quality and source', () => {
  const rows = [
    { tag: 'forklift-1', stale: false, quality: 'ok', source: 'fused' },
    { tag: 'forklift-2', stale: false, quality: 'degraded', source: 'fused' },
    { tag: 'helmet-7', stale: true, quality: 'ok', source: 'uwb' },
  ];
  const ids = (f) => filterTagRows(rows, f).map((r) => r.tag);
  assert.deepEqual(ids({ search: 'FORK' }), ['forklift-1', 'forklift-2'], 'case-insensitive substring');
  assert.deepEqual(ids({ quality: 'ok' }), ['forklift-1'], 'a stale tag is not counted as ok');
  assert.deepEqual(ids({ quality: 'stale' }), ['helmet-7']);
  assert.deepEqual(ids({ source: 'uwb' }), ['helmet-7']);
  assert.deepEqual(ids({ search: 'lift', quality: 'degraded', source: 'fused' }), ['forklift-2']);
  assert.deepEqual(ids({ search: '  ' }), rows.map((r) => r.tag), 'blank search: everything');
});

test('web.list_rows: anchor range rates from two snapshots; surveyed beside configured', () => {
  const before = { snapshot_ts: 10_000, anchors: [{ id: 'A0', ranges: 100 }, { id: 'A1', ranges: 50 }] };
  const after = { snapshot_ts: 12_000, anchors: [{ id: 'A0', ranges: 140, rejected_share: 0.25, last_ts: 11_900 }, { id: 'A1', ranges: 50, rejected_share: 0, last_ts: 5000 }, { id: 'A9', ranges: 3, rejected_share: 0, last_ts: 1000 }] };
  const rates = rangeRates(before, after);
  assert.equal(rates.get('A0'), 20, '40 ranges in 2 s');
  assert.equal(rates.get('A1'), 0);
  assert.equal(rates.get('A9'), null, 'no earlier count');
  assert.equal(rangeRates(null, after).get('A0'), null);
  const survey = { result: { anchors: [{ id: 'A0', x: 0.01, y: 0, z: 2, difference_m: { total: 0.01 } }] } };
  const rows = anchorRows([{ id: 'A0', x: 0, y: 0, z: 2 }, { id: 'A1', x: 5, y: 0, z: 2 }],
    { tracking: after, rates, survey, ageOfTs: (ts) => (12_000 - ts) / 1000 });
  assert.deepEqual(rows.map((r) => r.id), ['A0', 'A1', 'A9'], 'configured first, then one that ranged but was replaced');
  assert.equal(rows[0].rejectedShare, 0.25);
  assert.equal(rows[0].lastSeenS, 0.1);
  assert.deepEqual(rows[0].surveyed, { x: 0.01, y: 0, z: 2 });
  assert.equal(rows[0].differenceM, 0.01);
  assert.equal(rows[1].surveyed, null);
  assert.equal(rows[2].inSet, false);
  assert.equal(rows[2].configured, null);
});

test('web.list_rows: the same snapshot keeps the rates while recent, and reads 0 once the run stopped copying', () => {
  const a = { now_ts: 10_050, snapshot_ts: 10_000, anchors: [{ id: 'A0', ranges: 100 }] };
  const b = { now_ts: 12_050, snapshot_ts: 12_000, anchors: [{ id: 'A0', ranges: 140 }] };
  let kept = nextRates(null, a, new Map());
  assert.equal(kept.rates.get('A0'), null, 'one snapshot: no rate yet');
  kept = nextRates(kept.tracking, b, kept.rates);
  assert.equal(kept.rates.get('A0'), 20);
  const again = nextRates(kept.tracking, { ...b, now_ts: 12_500 }, kept.rates);
  assert.equal(again.rates.get('A0'), 20, 'a recent snapshot answered twice keeps its rate');
  const still = nextRates(kept.tracking, { ...b, now_ts: 12_000 + STILL_SNAPSHOT_MS + 1 }, kept.rates);
  assert.equal(still.rates.get('A0'), 0, 'a snapshot nobody renews: nothing arrives');
});
