// A full disk, for real: PRAGMA max_page_count (the store's max_db_bytes quota) makes the real
// SQLite file report SQLITE_FULL exactly as a full file system does. The writer must stop writing,
// drop with a count in bounded memory, raise the alarm in health and /metrics, keep serving reads,
// and resume by itself when space returns (quota raised, or retention frees pages).
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "api_test_util.h"

using namespace std::chrono_literals;
using uwbfuse::fusion::FixSource;
using uwbfuse::server::store::SqliteStore;
using uwbfuse::server::store::Store;
using uwbfuse::server::store::StoreCounters;
using uwbfuse::test::RawDb;
using uwbfuse::test::TempDir;

namespace {

// Submits fixes in flushed chunks until the store reports "full"; returns the rows written.
std::uint64_t fill_until_full(Store& store, std::int64_t run, int& t) {
  for (int chunk = 0; chunk < 1000 && store.counters().state != "full"; ++chunk) {
    for (int i = 0; i < 200; ++i, ++t) store.submit(uwbfuse::test::make_fix(run, "T0", FixSource::Fused, t * 0.01, 1000 + t));
    store.flush();
  }
  return store.counters().written_fixes;
}

}  // namespace

TEST_CASE("a full database stops writing, raises the alarm, keeps serving, and resumes when space returns",
          "[store.full]") {
  TempDir dir;
  auto o = uwbfuse::test::options_for(dir);
  o.max_db_bytes = 512 * 1024;   // 128 pages of 4 KiB
  o.full_retry_ms = 20;
  o.queue_capacity = 1000;
  SqliteStore store(o);
  uwbfuse::server::api::RestApi api(store, [] { return nlohmann::json{{"status", "ok"}}; });
  const auto run = store.begin_run("r", 1, "{}");
  int t = 0;
  const std::uint64_t written = fill_until_full(store, run, t);
  auto c = store.counters();
  REQUIRE(c.state == "full");
  CHECK(written > 500);  // the quota held a few thousand fixes before it filled
  CHECK(c.full_events == 1);
  CHECK(c.dropped_while_full > 0);
  CHECK(c.alarm.find("database or disk is full") != std::string::npos);
  CHECK(c.alarm.find("Free disk space") != std::string::npos);
  CHECK(c.db_bytes <= o.max_db_bytes);

  // Producers are never blocked for long: 20,000 more rows (20 times the queue) go through,
  // dropped and counted; the queue never exceeds its capacity.
  const std::uint64_t dropped_before = c.dropped_while_full;
  std::size_t max_depth = 0;
  for (int i = 0; i < 20000; ++i, ++t) {
    store.submit(uwbfuse::test::make_fix(run, "T0", FixSource::Fused, t * 0.01, 1000 + t));
    if (i % 1000 == 0) max_depth = std::max(max_depth, store.counters().queue_depth);
  }
  store.flush();
  c = store.counters();
  CHECK(max_depth <= o.queue_capacity);
  CHECK(c.dropped_while_full - dropped_before == 20000);
  CHECK(c.written_fixes == written);
  CHECK(c.full_events == 1);  // one alarm, not one per batch

  // Reads still answer; health and /metrics show the alarm.
  CHECK(store.fixes_page({}, std::nullopt, 10).fixes.size() == 10);
  const auto health = uwbfuse::test::json_body(api.handle(uwbfuse::test::request("GET", "/api/v1/health")));
  CHECK(health["status"] == "degraded");
  CHECK(health["storage"]["state"] == "full");
  CHECK(health["storage"]["alarm"].get<std::string>().find("writing stopped") != std::string::npos);
  CHECK(health["storage"]["dropped_while_full"].get<std::uint64_t>() == c.dropped_while_full);
  // The reason, in words, as the status's own (nothing else is wrong here).
  CHECK(health["reason"].get<std::string>().rfind("storage full: ", 0) == 0);
  CHECK(health["reason"].get<std::string>().find("Free disk space") != std::string::npos);
  CHECK(health["reasons"].size() == 1);
  const auto metrics = api.handle(uwbfuse::test::request("GET", "/metrics")).body;
  CHECK(metrics.find("uwbfuse_store_alarm 1") != std::string::npos);
  CHECK(metrics.find("uwbfuse_store_full_events_total 1") != std::string::npos);
  CHECK(metrics.find("uwbfuse_store_state{state=\"full\"} 1") != std::string::npos);

  // Space returns: writing resumes by itself within full_retry_ms, and new rows are stored.
  store.set_max_db_bytes(0);
  const auto give_up = std::chrono::steady_clock::now() + 10s;
  while (store.counters().state == "full" && std::chrono::steady_clock::now() < give_up) {
    store.submit(uwbfuse::test::make_fix(run, "T0", FixSource::Fused, t * 0.01, 1000 + t));
    ++t;
    store.flush();
    std::this_thread::sleep_for(5ms);
  }
  c = store.counters();
  REQUIRE(c.state == "ok");
  CHECK(c.alarm.empty());
  for (int i = 0; i < 500; ++i, ++t) store.submit(uwbfuse::test::make_fix(run, "T9", FixSource::Uwb, t * 0.01, 1000 + t));
  store.flush();
  CHECK(RawDb(dir.file("test.db")).scalar("SELECT COUNT(*) FROM fixes WHERE tag = 'T9'") == 500);
  CHECK(static_cast<std::int64_t>(store.counters().written_fixes) ==
        RawDb(dir.file("test.db")).scalar("SELECT COUNT(*) FROM fixes"));
  const auto healthy = uwbfuse::test::json_body(api.handle(uwbfuse::test::request("GET", "/api/v1/health")));
  CHECK(healthy["status"] == "ok");
  CHECK_FALSE(healthy.contains("reasons"));
  CHECK(healthy["storage"]["alarm"].is_null());
}

TEST_CASE("retention frees pages in a full database and writing resumes", "[store.full]") {
  TempDir dir;
  auto o = uwbfuse::test::options_for(dir);
  o.max_db_bytes = 512 * 1024;
  o.full_retry_ms = 20;
  SqliteStore store(o);
  const auto run = store.begin_run("r", 1, "{}");
  int t = 0;
  const std::uint64_t written = fill_until_full(store, run, t);
  REQUIRE(store.counters().state == "full");
  store.close();

  // Reopen with a row limit of half what fitted: the pruner deletes the oldest rows, their pages
  // go to the free list, and the next probe batch fits.
  o.retention.fixes.max_rows = static_cast<std::int64_t>(written / 2);
  o.retention.interval_ms = 10;
  SqliteStore again(o);
  const auto give_up = std::chrono::steady_clock::now() + 10s;
  std::uint64_t stored_after = 0;
  while (std::chrono::steady_clock::now() < give_up) {
    for (int i = 0; i < 50; ++i, ++t) again.submit(uwbfuse::test::make_fix(run, "T5", FixSource::Uwb, t * 0.01, 1000 + t));
    again.flush();
    stored_after = again.counters().written_fixes;
    if (stored_after >= 500) break;
  }
  const auto c = again.counters();
  CHECK(stored_after >= 500);
  CHECK(c.state == "ok");
  CHECK(c.retention_counters.pruned_fixes >= written / 2);
}
