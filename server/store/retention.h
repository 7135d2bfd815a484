#pragma once
// Retention: how long fixes and raw measurements are kept, and the pruner that deletes older rows.
// The store's writer thread calls Pruner::step() between batches, so there is only ever one writer
// and pruning never waits for a lock or makes ingest wait for one: each step is one short
// transaction deleting at most batch_rows rows per table (the oldest first).
#include <cstdint>
#include <string>

namespace uwbfuse::server::store {

class Db;

// Per table: rows older than max_age_days and rows beyond the newest max_rows are deleted.
// 0 means "no limit" for either.
struct TableRetention {
  double max_age_days = 0;       // days (fractions allowed: 0.5 = 12 h)
  std::int64_t max_rows = 0;     // rows
  bool limited() const { return max_age_days > 0 || max_rows > 0; }
};

struct RetentionOptions {
  TableRetention fixes;
  TableRetention measurements;
  int interval_ms = 1000;        // how often the writer looks for rows to prune when none were due
  int batch_rows = 500;          // at most this many rows per table per delete transaction
  bool enabled() const { return fixes.limited() || measurements.limited(); }
};

// What pruning has done since the store opened (shown under storage.retention in health).
struct RetentionCounters {
  std::uint64_t pruned_fixes = 0;
  std::uint64_t pruned_measurements = 0;
  std::uint64_t steps = 0;             // delete transactions run
  std::uint64_t errors = 0;            // failed steps (retried at the next interval)
  std::int64_t last_step_ts = 0;       // epoch ms of the last step, 0 = none yet
  double last_step_ms = 0;             // wall time of the last step, ms
  bool catching_up = false;            // the last step hit batch_rows: more old rows remain
  std::string last_error;
};

struct PruneResult {
  std::int64_t fixes = 0;          // rows deleted
  std::int64_t measurements = 0;
  bool more = false;               // a table had batch_rows rows to delete: run again soon
};

// One pruning step into the counters, by either engine's writer: its result, how long it took
// (ms), when it ran (epoch ms), and its error (empty: it succeeded; otherwise retried after
// interval_ms, as the message says).
void count_prune_step(RetentionCounters& c, const PruneResult& r, double ms, std::int64_t now_ts,
                      const std::string& error, int interval_ms);

// The pruner's statements (?1 = cutoff epoch ms or id bound, ?2 = row limit), public so a test can
// check their query plans: each reads an index or the rowid in order, never a full scan or a sort.
extern const char* const kDeleteOldFixesSql;         // age, through fixes_ts (ts, id)
extern const char* const kDeleteOldMeasurementsSql;  // age, the ?2 oldest rowids only
std::string delete_beyond_rows_sql(const std::string& table);  // ids <= ?1, oldest first

class Pruner {
 public:
  Pruner(Db& db, RetentionOptions options) : db_(db), opt_(options) {}
  // One delete transaction over both tables, at wall-clock time now_ms (epoch ms). Throws
  // SqliteError; the transaction is then rolled back and nothing is deleted.
  PruneResult step(std::int64_t now_ms);
  const RetentionOptions& options() const { return opt_; }

 private:
  Db& db_;
  RetentionOptions opt_;
};

}  // namespace uwbfuse::server::store
