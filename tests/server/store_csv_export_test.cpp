// The pipelined CSV export: ReadAhead's bounded double buffer (order, the last batch, errors,
// stopping mid-export) and FixCsvCursor over a real SQLite file in both modes when the database
// fails mid-export or the cursor is dropped mid-export.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <stdexcept>
#include <thread>

#include "server/store/fix_csv_cursor.h"
#include "server/store/read_ahead.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;
using fusion::FixSource;
using test::RawDb;
using test::TempDir;

namespace {

// Runs `fn` on a thread of its own and says whether it returned within `limit`: a join that hangs
// fails the test instead of hanging it (the thread is then left behind, detached).
bool returns_within(std::chrono::seconds limit, std::function<void()> fn) {
  auto done = std::make_shared<std::promise<void>>();
  auto f = done->get_future();
  std::thread([done, fn = std::move(fn)] {
    fn();
    done->set_value();
  }).detach();
  return f.wait_for(limit) == std::future_status::ready;
}

// A filler of `batches` batches of `rows` rows (the last one `last_rows`), each row's id its
// running number; counts the batches it started.
struct CountingFill {
  int batches, rows, last_rows;
  std::shared_ptr<std::atomic<int>> started = std::make_shared<std::atomic<int>>(0);
  bool operator()(ExportBatch& b) const {
    const int k = (*started)++;
    const int n = k == batches - 1 ? last_rows : rows;
    for (int i = 0; i < n; ++i) {
      ExportRow r;
      r.id = static_cast<std::int64_t>(k) * rows + i;
      r.tag_offset = static_cast<std::uint32_t>(b.tags.size());
      r.tag_size = 1;
      b.tags.push_back(static_cast<char>('a' + k % 26));
      b.rows.push_back(r);
    }
    return k < batches - 1;
  }
};

}  // namespace

TEST_CASE("read-ahead hands over every batch in order, then ends", "[store.export]") {
  for (const int last_rows : {3, 0, 10}) {  // a short last batch, an empty one, a full one that says it is last
    CAPTURE(last_rows);
    CountingFill fill{25, 10, last_rows};
    ReadAhead ahead(fill);
    std::int64_t next_id = 0;
    int batches = 0;
    while (ahead.take([&](const ExportBatch& b) {
      for (const auto& r : b.rows) {
        CHECK(r.id == next_id++);
        CHECK(b.tag(r) == std::string(1, static_cast<char>('a' + batches % 26)));
      }
      ++batches;
    })) {
    }
    CHECK(batches == 25);
    CHECK(next_id == 24 * 10 + last_rows);
    CHECK(*fill.started == 25);
    CHECK_FALSE(ahead.take([](const ExportBatch&) { FAIL("a batch after the end"); }));
  }
}

TEST_CASE("read-ahead never fills more than two batches the consumer has not handed back", "[store.export]") {
  auto taken = std::make_shared<std::atomic<int>>(0);
  auto max_ahead = std::make_shared<std::atomic<int>>(0);
  CountingFill counting{200, 5, 5};
  ReadAhead ahead([=](ExportBatch& b) {
    // This fill is batch number `started`; the consumer has handed back at most `taken`.
    const int ahead_now = *counting.started + 1 - *taken;
    if (ahead_now > *max_ahead) *max_ahead = ahead_now;
    return counting(b);
  });
  // A slow consumer: the reader runs ahead until both batches wait.
  while (ahead.take([&](const ExportBatch&) {
    if (*taken % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ++*taken;
  })) {
  }
  CHECK(*taken == 200);
  CHECK(*max_ahead >= 1);
  CHECK(*max_ahead <= 2);  // the one being filled + one waiting or being formatted
}

TEST_CASE("read-ahead rethrows the filler's error after the batches filled before it", "[store.export]") {
  auto calls = std::make_shared<std::atomic<int>>(0);
  ReadAhead ahead([calls](ExportBatch& b) {
    if ((*calls)++ == 3) throw std::runtime_error("disk I/O error");
    b.rows.emplace_back();
    return true;
  });
  int got = 0;
  try {
    while (ahead.take([&](const ExportBatch& b) { got += static_cast<int>(b.rows.size()); })) {
    }
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "disk I/O error");
  }
  CHECK(got == 3);
  CHECK(*calls == 4);  // the reader ended at the error
}

TEST_CASE("read-ahead stops and joins when dropped: idle, waiting with full batches, mid-fill", "[store.export]") {
  SECTION("never taken from") {
    CHECK(returns_within(std::chrono::seconds(10), [] { ReadAhead a(CountingFill{1'000'000, 10, 10}); }));
  }
  SECTION("after one batch, the reader waiting for room") {
    CountingFill fill{1'000'000, 10, 10};
    CHECK(returns_within(std::chrono::seconds(10), [fill] {
      ReadAhead a(fill);
      a.take([](const ExportBatch&) {});
      // Wait until the reader has filled both batches again and blocks.
      while (*fill.started < 3) std::this_thread::yield();
    }));
    CHECK(*fill.started == 3);  // the taken one and the two waiting: none more
  }
  SECTION("while a slow fill runs") {
    auto in_fill = std::make_shared<std::atomic<bool>>(false);
    CHECK(returns_within(std::chrono::seconds(10), [in_fill] {
      ReadAhead a([in_fill](ExportBatch&) {
        *in_fill = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        return true;
      });
      while (!*in_fill) std::this_thread::yield();
    }));
  }
}

namespace {

// 100 fixes in a database file, the store closed again: the tests below reach the file only
// through FixCsvCursor and a plain connection.
std::string hundred_fixes(const TempDir& dir) {
  const auto o = test::options_for(dir);
  SqliteStore store(o);
  const auto run = store.begin_run("export", 1000, "{}");
  for (int i = 0; i < 100; ++i) store.submit(test::make_fix(run, "T1", FixSource::Uwb, i * 0.1, 10'000 + i));
  store.flush();
  return o.path;
}

}  // namespace

TEST_CASE("a database error mid-export reaches the caller after the rows read before it, then the export ends", "[store.export]") {
  for (const auto mode : {CsvExportMode::Serial, CsvExportMode::Pipelined}) {
    CAPTURE(mode == CsvExportMode::Pipelined);
    TempDir dir;
    const auto path = hundred_fixes(dir);
    auto open = std::make_shared<std::atomic<int>>(0);
    auto cursor = std::make_unique<FixCsvCursor>(path, FixFilter{}, 10, std::nullopt, open, mode);
    std::string out;
    REQUIRE(cursor->next(out));
    // The statement is re-prepared on its next step and finds no table: a real SQLite error.
    RawDb(path).exec("DROP TABLE fixes");
    bool threw = false;
    try {
      while (cursor->next(out)) {
      }
    } catch (const SqliteError& e) {
      threw = true;
      CHECK(std::string(e.what()).find("fixes") != std::string::npos);
    }
    CHECK(threw);
    // Serial: nothing after the drop. Pipelined: at most the two chunks read ahead.
    const std::uint64_t rows = cursor->rows_written();
    if (mode == CsvExportMode::Serial) CHECK(rows == 10);
    CHECK(rows <= 30);
    CHECK(rows % 10 == 0);  // whole chunks only
    CHECK(static_cast<std::uint64_t>(std::count(out.begin(), out.end(), '\n')) == rows);
    CHECK_FALSE(cursor->next(out));
    CHECK(returns_within(std::chrono::seconds(10), [&] { cursor.reset(); }));
    CHECK(*open == 0);
  }
}

TEST_CASE("a pipelined export dropped mid-export joins its reader and releases its slot", "[store.export]") {
  TempDir dir;
  const auto path = hundred_fixes(dir);
  auto open = std::make_shared<std::atomic<int>>(0);
  for (const int taken : {0, 1, 3}) {
    CAPTURE(taken);
    auto cursor = std::make_unique<FixCsvCursor>(path, FixFilter{}, 10, std::nullopt, open, CsvExportMode::Pipelined);
    CHECK(*open == 1);
    std::string out;
    for (int i = 0; i < taken; ++i) REQUIRE(cursor->next(out));
    CHECK(cursor->rows_written() == static_cast<std::uint64_t>(taken) * 10);
    CHECK(returns_within(std::chrono::seconds(10), [&] { cursor.reset(); }));
    CHECK(*open == 0);
  }
  // The file is untouched and a new export reads all of it.
  FixCsvCursor again(path, FixFilter{}, 10, std::nullopt, nullptr, CsvExportMode::Pipelined);
  std::string out;
  while (again.next(out)) {
  }
  CHECK(again.rows_written() == 100);
}
