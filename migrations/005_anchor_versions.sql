-- 005: every anchor layout that was replaced (PUT /api/v1/anchors, a survey applied, a restore,
-- a serve start whose configuration differs from the stored set), so an admin can list and
-- restore it (GET /api/v1/anchors/versions, POST /api/v1/anchors/versions/{id}/restore).
-- id is the version number; ts the epoch ms it was replaced; reason what replaced it; anchors
-- the layout as a JSON array of {"id","x","y","z"} (metres), in its insertion order. The store
-- keeps the newest 100 versions (docs/storage.md): a layout is at most 32 anchors, ~2 KB.
CREATE TABLE anchor_versions (
  id      INTEGER PRIMARY KEY,
  ts      INTEGER NOT NULL,
  reason  TEXT    NOT NULL,
  anchors TEXT    NOT NULL
);
