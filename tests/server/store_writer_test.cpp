// The batched writer: everything submitted is committed, backpressure loses nothing, close() flushes,
// a failing database is reported instead of hanging.
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;
using fusion::FixSource;
using test::RawDb;
using test::TempDir;

namespace {

// Waits (bounded, polling) for a condition another thread makes true; fails instead of hanging.
template <class F>
bool eventually(F f) {
  for (int i = 0; i < 2000; ++i) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace

TEST_CASE("50,000 fixes and measurements from two threads are all committed by flush()", "[store.writer]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto run = store.begin_run("bulk", 1'765'584'000'000, R"({"sim":"paper"})");
  constexpr int kFixes = 50'000, kMeasurements = 30'000;
  std::thread meas([&] {
    for (int i = 0; i < kMeasurements; ++i)
      store.submit_measurement(run, i * 0.01, "range", "T0",
                               R"({"type":"range","t":)" + std::to_string(i * 0.01) + R"(,"tag":"T0","anchor":"A0","d":1.0})");
  });
  for (int i = 0; i < kFixes; ++i)
    store.submit(test::make_fix(run, i % 2 ? "T1" : "T0", i % 3 ? FixSource::Uwb : FixSource::Fused, i * 0.02,
                                1'765'584'000'000 + i));
  meas.join();
  store.flush();

  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == kFixes);
  CHECK(raw.scalar("SELECT COUNT(*) FROM measurements") == kMeasurements);
  CHECK(raw.scalar("SELECT COUNT(DISTINCT t) FROM fixes") == kFixes);
  const auto c = store.counters();
  CHECK(c.written_fixes == kFixes);
  CHECK(c.written_measurements == kMeasurements);
  CHECK(c.queue_depth == 0);
  CHECK(c.errors == 0);
  CHECK(c.state == "ok");
  // A batch holds at most batch_max_rows rows, so at least this many commits happened.
  CHECK(c.batches >= (kFixes + kMeasurements) / 2000);
  CHECK(c.batches < kFixes + kMeasurements);  // and rows were grouped, not one commit per row

  // Values survive exactly (doubles bound as REAL, not text).
  const auto page = store.fixes_page({}, std::nullopt, 1);
  REQUIRE(page.fixes.size() == 1);
  const auto expect = test::make_fix(run, "T0", FixSource::Fused, 0.0, 1'765'584'000'000);
  CHECK(page.fixes[0].fix.p == expect.p);
  CHECK(page.fixes[0].fix.sxy == expect.sxy);
  CHECK(page.fixes[0].fix.v == expect.v);
  CHECK(page.fixes[0].fix.ref_point == -1);
  CHECK(std::isnan(page.fixes[0].fix.err));
}

TEST_CASE("a full queue blocks submitters and loses nothing", "[store.writer]") {
  TempDir dir;
  auto o = test::options_for(dir);
  o.queue_capacity = 4;
  o.batch_max_rows = 3;
  o.busy_timeout_ms = 60'000;  // the writer must wait out the test's lock, not fail
  SqliteStore store(o);
  const auto run = store.begin_run("bp", 0, "{}");

  RawDb locker(dir.file("test.db"));
  locker.exec("BEGIN IMMEDIATE");  // hold the write lock: the writer stalls in its first batch
  constexpr int kRows = 200;
  std::thread producer([&] {
    for (int i = 0; i < kRows; ++i) store.submit(test::make_fix(run, "T0", FixSource::Uwb, i, i));
  });
  // With the writer stalled, the producer must fill the queue and then wait. The first block can
  // come before the writer takes its (stalling) first batch, which empties part of the queue for a
  // moment: the settled state is a full queue with the producer blocked.
  CHECK(eventually([&] {
    const auto c = store.counters();
    return c.blocked_submits >= 1 && c.queue_depth == 4;
  }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(store.counters().queue_depth == 4);  // and it stays full: nothing is written past the lock
  locker.exec("ROLLBACK");
  producer.join();
  store.flush();

  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == kRows);
  CHECK(raw.scalar("SELECT COUNT(DISTINCT ts) FROM fixes") == kRows);
  const auto c = store.counters();
  CHECK(c.written_fixes == kRows);
  CHECK(c.dropped_rows == 0);
  CHECK(c.blocked_submits >= 1);
}

TEST_CASE("close() commits what was queued; later submits are rejected and counted", "[store.writer]") {
  TempDir dir;
  {
    auto o = test::options_for(dir);
    o.batch_max_ms = 10'000;  // a long fill window: only close() can make the writer commit early
    SqliteStore store(o);
    for (int i = 0; i < 10'000; ++i) store.submit(test::make_fix(1, "T0", FixSource::Fused, i, i));
    store.close();
    store.submit(test::make_fix(1, "T0", FixSource::Fused, 1e6, 1));
    const auto c = store.counters();
    CHECK(c.written_fixes == 10'000);
    CHECK(c.rejected_rows == 1);
    CHECK(c.state == "closed");
    store.close();  // idempotent
  }
  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == 10'000);
}

TEST_CASE("the destructor flushes too", "[store.writer]") {
  TempDir dir;
  {
    auto o = test::options_for(dir);
    o.batch_max_ms = 10'000;
    SqliteStore store(o);
    for (int i = 0; i < 777; ++i) store.submit_measurement(1, i, "imu", "T0", "{}");
  }
  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM measurements") == 777);
}

TEST_CASE("rows with a non-finite time or an oversized line are rejected at submit", "[store.writer]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  store.submit(test::make_fix(1, "T0", FixSource::Uwb, std::numeric_limits<double>::quiet_NaN(), 1));
  store.submit_measurement(1, std::numeric_limits<double>::infinity(), "imu", "T0", "{}");
  store.submit_measurement(1, 1.0, "range", "T0", std::string(100'000, 'x'));  // over the 64 KiB line cap
  store.submit(test::make_fix(1, "T0", FixSource::Uwb, 1.0, 1));
  store.flush();
  const auto c = store.counters();
  CHECK(c.rejected_rows == 3);
  CHECK(c.written_fixes == 1);
  CHECK(c.written_measurements == 0);
}

TEST_CASE("a batch SQLite refuses is retried, then dropped and reported; flush() does not hang", "[store.writer]") {
  TempDir dir;
  auto o = test::options_for(dir);
  o.batch_max_ms = 10'000;  // only flush() ends the fill window: the five rows form one batch
  SqliteStore store(o);
  {
    RawDb raw(dir.file("test.db"));
    raw.exec("DROP TABLE fixes");  // every insert now fails
  }
  for (int i = 0; i < 5; ++i) store.submit(test::make_fix(1, "T0", FixSource::Uwb, i, i));
  store.flush();
  const auto c = store.counters();
  CHECK(c.dropped_rows == 5);
  CHECK(c.errors == 2);  // two attempts
  CHECK(c.state == "error");
  CHECK_THAT(c.last_error, Catch::Contains("no such table"));
  CHECK(c.written_fixes == 0);
}
