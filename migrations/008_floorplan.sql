-- 007: the site's floor plan (docs/api.md, "Floor plan"): one image drawn under the dashboard's
-- plan, and where it lies in the anchors' frame. Each table holds at most one row (id 1); the
-- placement is kept apart from the image so a revised drawing of the same site keeps it.
CREATE TABLE floorplan (
  id         INTEGER PRIMARY KEY CHECK (id = 1),
  media_type TEXT    NOT NULL CHECK (media_type IN ('image/png', 'image/jpeg', 'image/svg+xml')),
  image      BLOB    NOT NULL,            -- the uploaded bytes, as sent (at most 20 MiB)
  sha256     TEXT    NOT NULL,            -- hex digest of image: the ETag
  updated_ts INTEGER NOT NULL             -- epoch ms
);
CREATE TABLE floorplan_placement (
  id               INTEGER PRIMARY KEY CHECK (id = 1),
  origin_x         REAL    NOT NULL,      -- m: where the image's top-left corner lies
  origin_y         REAL    NOT NULL,      -- m
  metres_per_pixel REAL    NOT NULL CHECK (metres_per_pixel > 0),
  rotation_deg     REAL    NOT NULL,      -- degrees, counter-clockwise from the frame's x axis
  updated_ts       INTEGER NOT NULL       -- epoch ms
);
