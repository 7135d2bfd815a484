// Reads: keyset pagination, filters (checked against a brute-force filter of what was written),
// index use, last fix per tag, anchors, reference points, runs, the CSV cursor.
#include <catch2/catch.hpp>

#include <algorithm>
#include <limits>
#include <map>
#include <set>
#include <thread>

#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;
using fusion::FixSource;
using test::RawDb;
using test::TempDir;

namespace {

struct Written {
  std::vector<server::FixRecord> fixes;
};

// 1200 fixes, two runs, three tags, both sources; ts repeats (37 fixes share each ms) so the
// (ts, id) tie-break is exercised. t is unique and identifies a fix.
Written fill(Store& store) {
  Written w;
  const auto r1 = store.begin_run("one", 1000, "{}");
  const auto r2 = store.begin_run("two", 2000, "{}");
  const char* tags[] = {"T0", "T1", "T2"};
  for (int i = 0; i < 1200; ++i) {
    auto f = test::make_fix(i < 700 ? r1 : r2, tags[i % 3], i % 2 ? FixSource::Fused : FixSource::Uwb, i * 0.5,
                            1'000'000 + i / 37);
    w.fixes.push_back(f);
    store.submit(f);
  }
  store.flush();
  return w;
}

std::vector<StoredFix> read_all_pages(Store& store, const FixFilter& filter, int limit, int* pages = nullptr) {
  std::vector<StoredFix> out;
  std::optional<FixKey> after;
  int n = 0;
  for (;;) {
    auto page = store.fixes_page(filter, after, limit);
    ++n;
    REQUIRE(static_cast<int>(page.fixes.size()) <= limit);
    out.insert(out.end(), page.fixes.begin(), page.fixes.end());
    if (!page.next) break;
    REQUIRE(static_cast<int>(page.fixes.size()) == limit);
    after = page.next;
    REQUIRE(n < 100000);
  }
  if (pages) *pages = n;
  return out;
}

FixFilter make_filter(std::optional<std::string> tag, std::optional<FixSource> source = {},
                      std::optional<std::int64_t> run = {}, std::optional<std::int64_t> from = {},
                      std::optional<std::int64_t> to = {}) {
  FixFilter f;
  f.tag = std::move(tag);
  f.source = source;
  f.run = run;
  f.from_ts = from;
  f.to_ts = to;
  return f;
}

bool matches(const server::FixRecord& f, const FixFilter& q) {
  return (!q.tag || f.tag == *q.tag) && (!q.source || f.source == *q.source) && (!q.run || f.run_id == *q.run) &&
         (!q.from_ts || f.ts_ms >= *q.from_ts) && (!q.to_ts || f.ts_ms <= *q.to_ts);
}

std::string query_plan(const std::string& db_path, const std::string& sql) {
  RawDb raw(db_path);
  sqlite3_stmt* s = nullptr;
  REQUIRE(sqlite3_prepare_v2(raw.raw(), ("EXPLAIN QUERY PLAN " + sql).c_str(), -1, &s, nullptr) == SQLITE_OK);
  std::string plan;
  while (sqlite3_step(s) == SQLITE_ROW) plan += std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 3))) + "; ";
  sqlite3_finalize(s);
  return plan;
}

}  // namespace

TEST_CASE("cursor pages return every row exactly once, in (ts, id) order, when rows share ts", "[store.queries]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto w = fill(store);
  for (int limit : {1, 7, 37, 100, 1200, 5000}) {
    int pages = 0;
    const auto rows = read_all_pages(store, {}, limit, &pages);
    REQUIRE(rows.size() == w.fixes.size());
    std::set<std::int64_t> ids;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      ids.insert(rows[i].id);
      if (i) {
        const auto a = rows[i - 1].key(), b = rows[i].key();
        CHECK((a.ts < b.ts || (a.ts == b.ts && a.id < b.id)));
      }
    }
    CHECK(ids.size() == w.fixes.size());
    // No empty trailing page when the total divides evenly.
    CHECK(pages == static_cast<int>((w.fixes.size() + static_cast<std::size_t>(limit) - 1) / static_cast<std::size_t>(limit)));
  }
}

TEST_CASE("filters select exactly what a brute-force filter selects", "[store.queries]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto w = fill(store);
  std::vector<FixFilter> filters;
  filters.push_back({});
  filters.push_back(make_filter("T1"));
  filters.push_back(make_filter({}, FixSource::Fused));
  filters.push_back(make_filter("T2", FixSource::Uwb));
  filters.push_back(make_filter({}, {}, 2));
  filters.push_back(make_filter("T0", FixSource::Fused, 1));
  filters.push_back(make_filter({}, {}, {}, 1'000'005, 1'000'010));
  filters.push_back(make_filter("T1", {}, {}, 1'000'020));
  filters.push_back(make_filter({}, {}, 1, {}, 1'000'003));
  filters.push_back(make_filter("nobody"));
  for (const auto& q : filters) {
    std::multiset<double> expect;
    for (const auto& f : w.fixes)
      if (matches(f, q)) expect.insert(f.t);
    std::multiset<double> got;
    for (const auto& r : read_all_pages(store, q, 50)) {
      CHECK(matches(r.fix, q));
      got.insert(r.fix.t);
    }
    CHECK(got == expect);
  }
}

TEST_CASE("every fixes query shape reads an index in order (no full scan, no sort)", "[store.queries]") {
  TempDir dir;
  { SqliteStore store(test::options_for(dir)); }
  const std::string cols = "SELECT id FROM fixes WHERE (ts, id) > (?1, ?2)";
  for (const std::string where : {"", " AND tag = 'T0'", " AND tag = 'T0' AND source = 'uwb'", " AND run = 1",
                                  " AND run = 1 AND tag = 'T0' AND source = 'uwb'", " AND ts >= 5 AND ts <= 9"}) {
    const auto plan = query_plan(dir.file("test.db"), cols + where + " ORDER BY ts, id LIMIT 10");
    INFO(where << " -> " << plan);
    CHECK_THAT(plan, Catch::Contains("USING INDEX") || Catch::Contains("USING COVERING INDEX"));
    CHECK_THAT(plan, !Catch::Contains("TEMP B-TREE"));
  }
}

TEST_CASE("a page starting at `from` costs its own size, not its distance from the first row", "[store.queries]") {
  // Regression: with `from` as a second lower bound next to the keyset (ts, id) > (...), SQLite
  // seeked on the keyset and filtered `from`, visiting every row before it. Counted in SQLite VM
  // steps (deterministic), not time.
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto run = store.begin_run("r", 1, "{}");
  for (int i = 0; i < 20000; ++i)
    store.submit(test::make_fix(run, i % 2 ? "T1" : "T0", FixSource::Uwb, i * 0.1, 1'000'000 + i));
  store.flush();
  Db db(dir.file("test.db"), SQLITE_OPEN_READONLY);
  for (const auto& tag : {std::optional<std::string>{}, std::optional<std::string>{"T1"}}) {
    int steps_near = 0, steps_far = 0;
    for (const std::int64_t from : {1'000'100LL, 1'019'000LL}) {
      FixSelect select(db, make_filter(tag, {}, {}, from));
      std::vector<std::int64_t> ts;
      CHECK(select.read(std::nullopt, 10, [&](const StoredFix& f) { ts.push_back(f.fix.ts_ms); }) == 10);
      REQUIRE(!ts.empty());
      CHECK(ts.front() >= from);
      CHECK(ts.front() <= from + 1);
      (from < 1'010'000 ? steps_near : steps_far) = select.last_read_vm_steps();
    }
    INFO("tag " << tag.value_or("(any)") << ": " << steps_near << " VM steps near the start, " << steps_far << " far");
    CHECK(steps_far < 2 * steps_near + 100);
    CHECK(steps_far < 2000);  // ten rows; visiting the 19,000 rows before `from` takes > 19,000
  }
}

TEST_CASE("last fix per tag and source", "[store.queries]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto w = fill(store);
  std::map<std::pair<std::string, FixSource>, double> expect;  // newest by (ts, submit order)
  for (const auto& f : w.fixes) expect[{f.tag, f.source}] = f.t;
  const auto last = store.last_fixes();
  REQUIRE(last.size() == expect.size());
  for (const auto& r : last) CHECK(r.fix.t == expect.at({r.fix.tag, r.fix.source}));
}

TEST_CASE("anchors, reference points and runs", "[store.queries]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  store.put_anchors({{"A0", {0, 0, 0.3}}, {"A1", {1.2, 0, 0.3}}, {"A2", {0, 1.2, 0.3}}});
  store.put_anchors({{"B1", {1, 2, 3}}, {"A9", {-1, -2, -3}}});  // replaces, keeps given order
  const auto a = store.anchors();
  REQUIRE(a.size() == 2);
  CHECK(a[0].id == "B1");
  CHECK(a[1].id == "A9");
  CHECK(a[1].p == fusion::Vec3(-1, -2, -3));
  CHECK_THROWS_AS(store.put_anchors({{"A0", {0, 0, 0}}, {"A0", {1, 0, 0}}}), std::invalid_argument);
  CHECK(store.anchors().size() == 2);  // a refused set changes nothing

  store.put_reference_points({{"X", {5, 5, 5}}});
  const auto ids = store.put_reference_points({{"P1", {0.9, 0.9, 0.3}}, {"P2", {0.6, 0.9, 0.3}}, {"P3", {0.3, 0.9, 0.3}}});
  CHECK(ids == std::vector<std::int64_t>{1, 2, 3});
  const auto rp = store.reference_points();
  REQUIRE(rp.size() == 3);
  CHECK(rp[1].id == 2);
  CHECK(rp[1].point.name == "P2");
  CHECK(rp[1].point.p.x() == 0.6);

  CHECK_FALSE(store.latest_run());
  const auto r1 = store.begin_run("a", 100, R"({"k":1})");
  const auto r2 = store.begin_run("b", 200, "{}");
  store.end_run(r1, 150);
  CHECK(store.latest_run() == r2);
  const auto runs = store.runs();
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].id == r1);
  CHECK(runs[0].stopped_ts == 150);
  CHECK(runs[0].config == R"({"k":1})");
  CHECK_FALSE(runs[1].stopped_ts);
  CHECK(store.runs(1).size() == 1);
  CHECK(store.runs(1)[0].id == r2);
  CHECK_FALSE(store.run(999));
}

TEST_CASE("the CSV cursor streams the frozen selection in bounded chunks from another thread", "[store.queries]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto w = fill(store);
  const FixFilter q = make_filter("T1");
  auto cursor = store.open_fixes_csv(q, std::nullopt, 10);
  REQUIRE(cursor);
  // Rows written after the cursor opened are outside its selection.
  for (int i = 0; i < 50; ++i) store.submit(test::make_fix(1, "T1", FixSource::Uwb, 1e5 + i, 2'000'000));
  store.flush();

  std::string all = FixCsvCursor::header();
  int chunks = 0;
  std::size_t max_rows_in_chunk = 0;
  std::thread io([&] {  // as the network layer does: another thread, one call at a time
    std::string piece;
    for (;;) {
      piece.clear();
      const bool more = cursor->next(piece);
      max_rows_in_chunk = std::max<std::size_t>(max_rows_in_chunk, static_cast<std::size_t>(std::count(piece.begin(), piece.end(), '\n')));
      all += piece;
      if (!more) break;
      ++chunks;
    }
  });
  io.join();
  const auto expect = static_cast<std::size_t>(std::count_if(w.fixes.begin(), w.fixes.end(), [&](auto& f) { return matches(f, q); }));
  CHECK(static_cast<std::size_t>(std::count(all.begin(), all.end(), '\n')) == expect + 1);
  CHECK(cursor->rows_written() == expect);
  CHECK(max_rows_in_chunk <= 10);
  CHECK(chunks == static_cast<int>((expect + 9) / 10));
  CHECK(all.find(",100000,") == std::string::npos);
}

TEST_CASE("the CSV export writes each stored row as append_csv_row writes its decoded fix", "[store.queries]") {
  // The cursor formats straight from SQLite's columns; the decoded path is the reference, over
  // unknown values (NULL cells), negatives, exponents, every quality, tags that need quoting or defusing, one
  // longer than the row writer's inline tag buffer, in both modes and at chunk sizes that end
  // with a short chunk (7), with an empty one (8: 240 rows), one row each and all in one.
  TempDir dir;
  const auto o = test::options_for(dir);
  SqliteStore store(o);
  const auto run = store.begin_run("csv", 1000, "{}");
  const std::string long_tag = "=" + std::string(150, 'x') + ",\"q\"";
  const std::string tags[] = {"T0", "=cmd|x", "a,\"b\"", "-1", "@x\r\ny", "", long_tag};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 240; ++i) {
    auto f = test::make_fix(run, tags[i % 7], i % 2 ? FixSource::Fused : FixSource::Uwb, i * 0.37 - 20, 5'000 + i / 3);
    f.p = {-1.5e-7 * i, 123456.789 * i, i % 5 ? 0.3 : nan};
    f.sxy = i % 7 ? -3e-5 : nan;
    f.v = {i % 3 ? 0.01 : nan, 1e300, -0.0};
    if (i % 4) f.ref_point = 1 + i % 3;
    if (i % 4) f.err = i % 8 ? 0.042 * i : nan;
    f.quality = kFixQualities[i % 3];
    store.submit(f);
  }
  store.flush();
  const auto page = store.fixes_page({}, std::nullopt, 1000);
  REQUIRE(page.fixes.size() == 240);
  std::string expect = FixCsvCursor::header();
  for (const auto& r : page.fixes) append_csv_row(expect, kExportColumns, r.fix, r.id);

  for (const auto mode : {CsvExportMode::Serial, CsvExportMode::Pipelined}) {
    for (const int chunk : {7, 8, 1, 1000}) {
      CAPTURE(mode == CsvExportMode::Pipelined, chunk);
      FixCsvCursor cursor(o.path, {}, chunk, std::nullopt, nullptr, mode);
      std::string all = FixCsvCursor::header();
      int calls = 0;
      while (cursor.next(all)) ++calls;
      CHECK(all == expect);
      CHECK(cursor.rows_written() == 240);
      CHECK(calls == (240 + chunk - 1) / chunk);
      CHECK_FALSE(cursor.next(all));  // and stays ended
    }
  }
}

TEST_CASE("concurrent CSV exports are bounded", "[store.queries]") {
  TempDir dir;
  auto o = test::options_for(dir);
  o.max_csv_exports = 2;
  SqliteStore store(o);
  auto a = store.open_fixes_csv({});
  auto b = store.open_fixes_csv({});
  CHECK(a);
  CHECK(b);
  CHECK_FALSE(store.open_fixes_csv({}));
  a.reset();
  CHECK(store.open_fixes_csv({}));
}
