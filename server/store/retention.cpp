#include "server/store/retention.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>

#include "server/store/sqlite_db.h"

namespace uwbfuse::server::store {
namespace {

constexpr double kMsPerDay = 86'400'000.0;

std::int64_t cutoff_ms(std::int64_t now_ms, double days) {
  return now_ms - static_cast<std::int64_t>(std::llround(days * kMsPerDay));
}

// Ids are INTEGER PRIMARY KEY, assigned max+1 and deleted only from the oldest end, so they are
// dense: keeping ids above MAX(id) - max_rows keeps exactly the newest max_rows rows, without a
// COUNT(*) (a full scan in SQLite).
std::int64_t delete_beyond_rows(Db& db, const char* table, std::int64_t max_rows, int limit) {
  auto top = db.prepare(std::string("SELECT MAX(id) FROM ") + table);
  top.step();
  if (top.is_null(0)) return 0;
  const std::int64_t bound = top.i64(0) - max_rows;  // delete ids <= bound
  if (bound <= 0) return 0;
  auto del = db.prepare(delete_beyond_rows_sql(table));
  del.bind(1, bound).bind(2, limit).run();
  return sqlite3_changes(db.raw());
}

// fixes_ts (ts, id) makes this a range scan over the oldest rows.
std::int64_t delete_old_fixes(Db& db, std::int64_t cutoff, int limit) {
  auto del = db.prepare(kDeleteOldFixesSql);
  del.bind(1, cutoff).bind(2, limit).run();
  return sqlite3_changes(db.raw());
}

// measurements has no index on ts (it would cost every insert); ids grow with ts, so look only at
// the `limit` oldest ids and delete those older than the cutoff. Rows from before migration 003
// have no ts and take their run's start.
std::int64_t delete_old_measurements(Db& db, std::int64_t cutoff, int limit) {
  auto del = db.prepare(kDeleteOldMeasurementsSql);
  del.bind(1, cutoff).bind(2, limit).run();
  return sqlite3_changes(db.raw());
}

}  // namespace

const char* const kDeleteOldFixesSql =
    "DELETE FROM fixes WHERE id IN (SELECT id FROM fixes WHERE ts < ?1 ORDER BY ts, id LIMIT ?2)";

const char* const kDeleteOldMeasurementsSql =
    "DELETE FROM measurements WHERE id IN ("
    " SELECT m.id FROM (SELECT id, run, ts FROM measurements ORDER BY id LIMIT ?2) AS m"
    " WHERE COALESCE(m.ts, (SELECT started_ts FROM runs WHERE runs.id = m.run), 0) < ?1)";

std::string delete_beyond_rows_sql(const std::string& table) {
  return "DELETE FROM " + table + " WHERE id IN (SELECT id FROM " + table + " WHERE id <= ?1 ORDER BY id LIMIT ?2)";
}

PruneResult Pruner::step(std::int64_t now_ms) {
  PruneResult r;
  const int limit = std::max(opt_.batch_rows, 1);
  Transaction tx(db_);
  const auto table = [&](const TableRetention& t, const char* name, auto delete_old) {
    std::int64_t n = 0;
    if (t.max_age_days > 0) n += delete_old(db_, cutoff_ms(now_ms, t.max_age_days), limit);
    if (t.max_rows > 0 && n < limit) n += delete_beyond_rows(db_, name, t.max_rows, limit - static_cast<int>(n));
    if (n >= limit) r.more = true;
    return n;
  };
  r.fixes = table(opt_.fixes, "fixes", delete_old_fixes);
  r.measurements = table(opt_.measurements, "measurements", delete_old_measurements);
  tx.commit();
  return r;
}

void count_prune_step(RetentionCounters& c, const PruneResult& r, double ms, std::int64_t now_ts,
                      const std::string& error, int interval_ms) {
  ++c.steps;
  c.last_step_ts = now_ts;
  c.last_step_ms = ms;
  c.pruned_fixes += static_cast<std::uint64_t>(r.fixes);
  c.pruned_measurements += static_cast<std::uint64_t>(r.measurements);
  c.catching_up = r.more;
  if (!error.empty()) {
    ++c.errors;
    c.last_error = "pruning failed, retried in " + std::to_string(interval_ms) + " ms: " + error;
  }
}

}  // namespace uwbfuse::server::store
