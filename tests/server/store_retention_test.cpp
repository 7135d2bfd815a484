// Retention on the real SQLite file: rows older than the limit (or beyond the row limit) are
// deleted by the writer in small steps, newer rows stay, and ingest goes on meanwhile.
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "store_test_util.h"

using namespace std::chrono_literals;
using uwbfuse::server::store::SqliteStore;
using uwbfuse::server::store::Store;
using uwbfuse::server::store::StoreCounters;
using uwbfuse::test::RawDb;
using uwbfuse::test::TempDir;

namespace {

std::int64_t epoch_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr std::int64_t kDay = 86'400'000;

// Polls the counters until `done` holds; fails the test after 20 s instead of hanging.
template <class Pred>
StoreCounters wait_for(Store& store, Pred done) {
  const auto give_up = std::chrono::steady_clock::now() + 20s;
  for (;;) {
    auto c = store.counters();
    if (done(c) || std::chrono::steady_clock::now() > give_up) return c;
    std::this_thread::sleep_for(5ms);
  }
}

}  // namespace

TEST_CASE("fixes and measurements older than the age limit are pruned in small steps; newer ones stay",
          "[store.retention]") {
  TempDir dir;
  const std::int64_t now = epoch_ms();
  std::int64_t old_run = 0, new_run = 0;
  {
    // Measurements older than migration 003 (ts NULL) take their run's start as their age.
    SqliteStore seed(uwbfuse::test::options_for(dir));
    old_run = seed.begin_run("old", now - 10 * kDay, "{}");
    new_run = seed.begin_run("new", now, "{}");
  }
  {
    RawDb raw(dir.file("test.db"));
    raw.exec("WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 700) "
             "INSERT INTO measurements (run, t, kind, tag, line, ts) SELECT " + std::to_string(old_run) +
             ", i, 'imu', 'T0', '{}', " + std::to_string(now - 3 * kDay) + " FROM n");
    raw.exec("INSERT INTO measurements (run, t, kind, tag, line, ts) VALUES (" + std::to_string(old_run) +
             ", 1, 'range', 'T0', '{}', NULL)");
    raw.exec("INSERT INTO measurements (run, t, kind, tag, line, ts) VALUES (" + std::to_string(new_run) +
             ", 1, 'range', 'T0', '{}', NULL)");
  }
  auto o = uwbfuse::test::options_for(dir);
  o.retention.fixes.max_age_days = 2;
  o.retention.measurements.max_age_days = 2;
  o.retention.batch_rows = 100;
  o.retention.interval_ms = 10;
  SqliteStore store(o);
  // 1,000 fixes three days old, 500 from now; then ingest goes on while the old ones are pruned.
  for (int i = 0; i < 1000; ++i)
    store.submit(uwbfuse::test::make_fix(new_run, "T0", uwbfuse::fusion::FixSource::Fused, i * 0.01, now - 3 * kDay + i));
  for (int i = 0; i < 500; ++i)
    store.submit(uwbfuse::test::make_fix(new_run, "T1", uwbfuse::fusion::FixSource::Uwb, 10 + i * 0.01, now + i));
  for (int i = 0; i < 300; ++i) store.submit_measurement(new_run, i * 0.01, "imu", "T0", "{}");
  store.flush();

  const auto c = wait_for(store, [](const StoreCounters& k) {
    return k.retention_counters.pruned_fixes >= 1000 && k.retention_counters.pruned_measurements >= 701 &&
           !k.retention_counters.catching_up;
  });
  CHECK(c.retention_counters.pruned_fixes == 1000);
  CHECK(c.retention_counters.pruned_measurements == 701);  // 700 with an old ts + 1 of the old run
  // At most batch_rows rows per table per step: 1,000 old fixes need at least ten transactions.
  CHECK(c.retention_counters.steps >= 10);
  CHECK(c.retention_counters.errors == 0);
  CHECK(c.state == "ok");

  // Ingest continued: rows submitted after pruning started are all there.
  for (int i = 0; i < 200; ++i)
    store.submit(uwbfuse::test::make_fix(new_run, "T2", uwbfuse::fusion::FixSource::Fused, 20 + i * 0.01, epoch_ms()));
  store.flush();
  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes WHERE ts < " + std::to_string(now - 2 * kDay)) == 0);
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == 700);
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes WHERE tag = 'T1'") == 500);
  CHECK(raw.scalar("SELECT COUNT(*) FROM measurements") == 301);  // 300 new + the new run's NULL-ts row
  CHECK(raw.scalar("SELECT COUNT(*) FROM measurements WHERE run = " + std::to_string(old_run)) == 0);
  CHECK(raw.scalar("SELECT COUNT(*) FROM measurements WHERE ts IS NOT NULL AND ts < " + std::to_string(now - 2 * kDay)) == 0);
  CHECK(store.counters().written_fixes == 1700);
}

TEST_CASE("a row limit keeps exactly the newest rows", "[store.retention]") {
  TempDir dir;
  auto o = uwbfuse::test::options_for(dir);
  o.retention.fixes.max_rows = 300;
  o.retention.measurements.max_rows = 50;
  o.retention.batch_rows = 64;
  o.retention.interval_ms = 10;
  SqliteStore store(o);
  const auto run = store.begin_run("r", epoch_ms(), "{}");
  for (int i = 0; i < 1000; ++i)
    store.submit(uwbfuse::test::make_fix(run, "T0", uwbfuse::fusion::FixSource::Uwb, i * 0.1, 1000 + i));
  for (int i = 0; i < 120; ++i) store.submit_measurement(run, i * 0.1, "range", "T0", "{\"i\":" + std::to_string(i) + "}");
  store.flush();
  const auto c = wait_for(store, [](const StoreCounters& k) {
    return k.retention_counters.pruned_fixes >= 700 && k.retention_counters.pruned_measurements >= 70 &&
           !k.retention_counters.catching_up;
  });
  CHECK(c.retention_counters.pruned_fixes == 700);
  CHECK(c.retention_counters.pruned_measurements == 70);
  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == 300);
  CHECK(raw.scalar("SELECT MIN(ts) FROM fixes") == 1700);  // the newest 300 of ts 1000..1999
  CHECK(raw.scalar("SELECT COUNT(*) FROM measurements") == 50);
  CHECK(raw.scalar("SELECT MIN(t * 10) FROM measurements") == 70);
}

TEST_CASE("without retention nothing is pruned", "[store.retention]") {
  TempDir dir;
  SqliteStore store(uwbfuse::test::options_for(dir));
  const auto run = store.begin_run("r", 0, "{}");
  for (int i = 0; i < 100; ++i)
    store.submit(uwbfuse::test::make_fix(run, "T0", uwbfuse::fusion::FixSource::Uwb, i * 0.1, 1 + i));  // 1970
  store.flush();
  std::this_thread::sleep_for(50ms);
  const auto c = store.counters();
  CHECK_FALSE(c.retention.enabled());
  CHECK(c.retention_counters.steps == 0);
  CHECK(RawDb(dir.file("test.db")).scalar("SELECT COUNT(*) FROM fixes") == 100);
}

TEST_CASE("every pruning statement reads an index or the rowid in order, without a sort", "[store.retention]") {
  TempDir dir;
  { SqliteStore store(uwbfuse::test::options_for(dir)); }
  RawDb raw(dir.file("test.db"));
  const auto plan = [&](const std::string& sql) {
    sqlite3_stmt* s = nullptr;
    REQUIRE(sqlite3_prepare_v2(raw.raw(), ("EXPLAIN QUERY PLAN " + sql).c_str(), -1, &s, nullptr) == SQLITE_OK);
    std::string out;
    while (sqlite3_step(s) == SQLITE_ROW) out += std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 3))) + "; ";
    sqlite3_finalize(s);
    return out;
  };
  using namespace uwbfuse::server::store;
  const auto old_fixes = plan(kDeleteOldFixesSql);
  INFO(old_fixes);
  CHECK_THAT(old_fixes, Catch::Contains("INDEX fixes_ts"));
  CHECK_THAT(old_fixes, !Catch::Contains("TEMP B-TREE"));
  for (const std::string table : {"fixes", "measurements"}) {
    const auto rows = plan(delete_beyond_rows_sql(table));
    INFO(rows);
    CHECK_THAT(rows, Catch::Contains("SEARCH " + table + " USING INTEGER PRIMARY KEY (rowid<?)"));
    CHECK_THAT(rows, !Catch::Contains("TEMP B-TREE"));
  }
  const auto old_measurements = plan(kDeleteOldMeasurementsSql);
  INFO(old_measurements);
  CHECK_THAT(old_measurements, !Catch::Contains("TEMP B-TREE"));
  CHECK_THAT(old_measurements, Catch::Contains("SEARCH runs USING INTEGER PRIMARY KEY (rowid=?)"));
}
