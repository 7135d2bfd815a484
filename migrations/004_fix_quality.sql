-- 004: how far the estimator trusts each fix (fusion::FixQuality, docs/fusion.md "Quality"):
-- 'ok', 'degraded' (covariance above the configured bound, or degenerate anchor geometry) or
-- 'reinit' (the filter was just (re-)initialised). Fixes stored before this migration were made
-- by an engine that had no such notion and get 'ok', the default. SQLite checks the CHECK against
-- the existing rows when the column is added (3.37+); 'ok' passes. No index: no query filters on it.
ALTER TABLE fixes ADD COLUMN quality TEXT NOT NULL DEFAULT 'ok'
  CHECK (quality IN ('ok', 'degraded', 'reinit'));
