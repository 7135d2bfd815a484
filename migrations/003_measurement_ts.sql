-- 003: when each raw measurement was stored (Unix epoch ms), so retention can prune measurements
-- by age (docs/storage.md, "Retention"). Rows stored before this migration keep NULL here; the
-- pruner takes their run's started_ts instead. No index: measurement ids grow with ts, so the
-- pruner walks the oldest ids (the rowid order) and never needs one.
ALTER TABLE measurements ADD COLUMN ts INTEGER;
