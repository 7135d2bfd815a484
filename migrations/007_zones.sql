-- 007 (zones): named areas on the plan and the enter/exit events of tags (docs/api.md, "Zones").
-- zones: the set PUT /api/v1/zones stores, in its order; polygon is a JSON array of [x, y]
-- (metres), z_min/z_max metres or NULL (no bound). zone_options: the one row of set-wide options
-- (dwell_s, seconds on the run's clock a tag must stay on the new side before an event).
-- zone_events: one row per enter or exit, written through the store's batched writer; t is the
-- deciding fix's run clock (s), ts its wall clock (epoch ms). Kept like runs: retention does not
-- prune them (a few rows per tag and zone visit).
CREATE TABLE zones (
  id      TEXT    PRIMARY KEY,
  name    TEXT    NOT NULL,
  polygon TEXT    NOT NULL,
  z_min   REAL,
  z_max   REAL,
  ord     INTEGER NOT NULL
);
CREATE TABLE zone_options (
  id      INTEGER PRIMARY KEY CHECK (id = 1),
  dwell_s REAL    NOT NULL
);
CREATE TABLE zone_events (
  id    INTEGER PRIMARY KEY,
  run   INTEGER NOT NULL,
  tag   TEXT    NOT NULL,
  zone  TEXT    NOT NULL,
  event TEXT    NOT NULL CHECK (event IN ('enter', 'exit')),
  t     REAL    NOT NULL,
  ts    INTEGER NOT NULL
);
CREATE INDEX zone_events_ts ON zone_events (ts, id);
CREATE INDEX zone_events_tag_ts ON zone_events (tag, ts, id);
CREATE INDEX zone_events_zone_ts ON zone_events (zone, ts, id);
