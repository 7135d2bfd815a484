// Zones and who is inside them, DOM-free: the zone list of GET /api/v1/zones (with its
// occupants when the page loaded), kept current by the stream's zone events (docs/api.md,
// "Zones"). Applying an event is idempotent (a set per zone), so an event the GET already
// reflected changes nothing.

const ID_RE = /^[A-Za-z0-9_.:-]{1,64}$/;

// A stream zone message as {run, tag, zone, enter, t, ts}, or null when malformed.
export function parseZoneEvent(m) {
  if (!m || m.type !== 'zone' || typeof m.tag !== 'string' || !m.tag || typeof m.zone !== 'string' || !ID_RE.test(m.zone))
    return null;
  if (m.event !== 'enter' && m.event !== 'exit') return null;
  if (!Number.isFinite(m.ts) || !Number.isFinite(m.t)) return null;
  return { run: m.run, tag: m.tag, zone: m.zone, enter: m.event === 'enter', t: m.t, ts: m.ts };
}

// A zone id from a name: lower case, runs of other characters as '-', unique among `taken`.
export function zoneIdFor(name, taken) {
  let base = String(name).toLowerCase().normalize('NFKD').replace(/[^a-z0-9_.:]+/g, '-').replace(/^-+|-+$/g, '').slice(0, 60);
  if (!base) base = 'zone';
  let id = base;
  for (let k = 2; taken.has(id); k += 1) id = `${base}-${k}`;
  return id;
}

export class ZoneOccupancy {
  constructor() {
    this.zones = [];               // [{id, name, polygon, z_min, z_max}] as the server has them
    this.inside = new Map();       // zone id -> Set of tags
    this.events = 0;               // zone events applied since the page loaded
    this.lastEvent = null;
  }

  // From GET/PUT /api/v1/zones: the zones and their occupants now.
  setZones(list) {
    this.zones = list.map(({ id, name, polygon, z_min: zMin, z_max: zMax }) => ({ id, name, polygon, z_min: zMin, z_max: zMax }));
    this.inside = new Map(list.map((z) => [z.id, new Set(z.occupants || [])]));
  }

  // A parsed zone event; true when it changed an occupant list. Events of zones the page does not
  // know (a PUT from elsewhere, not yet reloaded) are counted but kept nowhere.
  apply(ev) {
    this.events += 1;
    this.lastEvent = ev;
    const set = this.inside.get(ev.zone);
    if (!set) return false;
    const had = set.has(ev.tag);
    if (ev.enter) set.add(ev.tag); else set.delete(ev.tag);
    return had !== ev.enter;
  }

  occupants(id) {
    return [...(this.inside.get(id) || [])].sort();
  }

  // The zones a tag is in now, in the zone list's order (the tag list's zone column).
  zonesOf(tag) {
    return this.zones.filter((z) => this.inside.has(z.id) && this.inside.get(z.id).has(tag));
  }
}
