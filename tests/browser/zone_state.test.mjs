// The zones panel's DOM-free parts under node: zone event parsing (and the batcher counting zone
// messages apart from fixes), the occupancy a page keeps from GET /api/v1/zones plus events, and
// zone ids made from names.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { parseZoneEvent, zoneIdFor, ZoneOccupancy } from '../../web/js/zone_state.js';
import { FixBatcher } from '../../web/js/fix_batcher.js';

const enter = { type: 'zone', run: 1, tag: 'T0', zone: 'dock', event: 'enter', t: 12.5, ts: 1765584012300 };

test('zones: a zone message parses; malformed ones do not', () => {
  assert.deepEqual(parseZoneEvent(enter), { run: 1, tag: 'T0', zone: 'dock', enter: true, t: 12.5, ts: 1765584012300 });
  assert.equal(parseZoneEvent({ ...enter, event: 'exit' }).enter, false);
  for (const bad of [{ ...enter, event: 'inside' }, { ...enter, zone: 'a b' }, { ...enter, tag: '' }, { ...enter, ts: 'now' },
    { ...enter, type: 'fix' }, null])
    assert.equal(parseZoneEvent(bad), null, JSON.stringify(bad));
});

test('zones: the batcher hands zone events on beside the fixes and counts each message once', async () => {
  const batches = [];
  const b = new FixBatcher((x) => batches.push(x), { ms: 1, max: 100 });
  b.push(JSON.stringify([enter, { ...enter, event: 'nope' }, { type: 'subscribed', tags: [], sources: [] }]));
  b.flush();
  assert.equal(batches.length, 1);
  const [batch] = batches;
  assert.equal(batch.zoneEvents.length, 1);
  assert.equal(batch.zoneEvents[0].zone, 'dock');
  assert.equal(batch.messages, 3);
  assert.equal(batch.bad, 1, 'the bad zone event is counted as bad');
  assert.equal(batch.ignored, 1, 'subscribed is another type');
  assert.equal(batch.fixes.length, 0);
});

test('zones: occupancy starts from the GET and follows events, idempotently', () => {
  const occ = new ZoneOccupancy();
  occ.setZones([{ id: 'dock', name: 'Dock', polygon: [[0, 0], [1, 0], [0, 1]], z_min: null, z_max: null, occupants: ['T2'] },
    { id: 'aisle', name: 'Aisle', polygon: [[0, 0], [2, 0], [0, 2]], z_min: null, z_max: 3, occupants: [] }]);
  assert.deepEqual(occ.occupants('dock'), ['T2']);
  assert.equal(occ.apply(parseZoneEvent(enter)), true);
  assert.equal(occ.apply(parseZoneEvent(enter)), false, 'an enter already reflected changes nothing');
  assert.deepEqual(occ.occupants('dock'), ['T0', 'T2']);
  assert.equal(occ.apply(parseZoneEvent({ ...enter, tag: 'T2', event: 'exit' })), true);
  assert.deepEqual(occ.occupants('dock'), ['T0']);
  assert.equal(occ.apply(parseZoneEvent({ ...enter, zone: 'elsewhere' })), false, 'an unknown zone is kept nowhere');
  assert.equal(occ.events, 4);
  assert.deepEqual(occ.occupants('aisle'), []);
  assert.equal(occ.zones[1].z_max, 3);
  occ.apply(parseZoneEvent({ ...enter, zone: 'aisle' }));
  assert.deepEqual(occ.zonesOf('T0').map((z) => z.id), ['dock', 'aisle'], 'a tag\'s zones, in the list\'s order');
  assert.deepEqual(occ.zonesOf('T2'), []);
});

test('zones: ids from names are the server\'s alphabet and unique', () => {
  assert.equal(zoneIdFor('Loading dock', new Set()), 'loading-dock');
  assert.equal(zoneIdFor('Loading dock', new Set(['loading-dock'])), 'loading-dock-2');
  assert.equal(zoneIdFor('  Zoné #1 ', new Set()), 'zone-1');
  assert.equal(zoneIdFor('***', new Set()), 'zone');
  assert.match(zoneIdFor('x'.repeat(100), new Set()), /^[a-z0-9_.:-]{1,64}$/);
});
