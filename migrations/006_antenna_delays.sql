-- 006: the devices' antenna delays (docs/commissioning.md, "Antenna-delay calibration"): a range
-- between devices i and j reads long by delta_i + delta_j. One row per device, written when an
-- admin applies a calibration or PUTs /api/v1/antenna-delays while serving; at start these rows
-- win over the configuration file's "antenna_delays" for their devices.
CREATE TABLE antenna_delays (
  kind       TEXT    NOT NULL CHECK (kind IN ('anchor', 'tag')),
  id         TEXT    NOT NULL,
  delta_m    REAL    NOT NULL,            -- m, the device's share of every range
  sigma_m    REAL    NOT NULL DEFAULT 0,  -- m, 1-sigma (0: not known)
  source     TEXT    NOT NULL,            -- how it was obtained ("PUT /api/v1/antenna-delays", "tag-delay job", ...)
  updated_ts INTEGER NOT NULL,            -- epoch ms
  PRIMARY KEY (kind, id)
);
