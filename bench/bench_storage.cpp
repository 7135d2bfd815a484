// Storage benchmarks on a real SQLite file in a temporary folder, removed afterwards:
//  - store_fixes_per_s: one million fixes through Store::submit -> the batched writer thread ->
//    committed (flush), 20 tag/source streams, every fix with a reference point and an error so
//    the statistics are kept too (the costliest case: a simulated or scored run).
//  - store_history_page_p50_ms / _p99_ms: GET /api/v1/fixes?...&limit=1000 through the REST
//    handler (RestApi::handle: parameter parsing, the indexed query, JSON of 1,000 fixes; no
//    network) on those one million fixes, 400 pages at random start times over four filter shapes.
//    store_history_page_p99_cpu_ms: the same pages' p99 in thread CPU time (what the code costs on
//    a machine shared with other work).
//  - store_csv_rows_per_s (and _per_cpu_s, CPU time of the whole process): GET /api/v1/fixes.csv
//    of all one million rows, the streamed body drained chunk by chunk exactly as the network
//    layer does (next_chunk), best of 3. The server's export is pipelined (a reader thread steps
//    SQLite while the caller formats), so it uses more CPU than wall time on two cores.
//    store_csv_rss_growth_kib: resident memory after the third export minus after the first (two
//    million rows streamed in between; constant memory is about zero).
//    store_csv_serial_rows_per_s / _per_cpu_s: the same export with FixCsvCursor in serial mode
//    (one thread), for the single-thread cost.
//  - store_prune_step_ms: one retention step (Pruner::step, a transaction deleting the default
//    RetentionOptions::batch_rows = 500 oldest fixes through the fixes_ts index) on the
//    million-row file, mean of 20 steps: how long pruning can hold up the writer between two
//    batches. Runs last: it deletes rows.
// The database is built once, by the first of these to run (that build is the fixes/s number).
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/bench_registry.h"
#include "bench/proc_status.h"
#include "server/api/rest_api.h"
#include "server/store/retention.h"
#include "server/store/sqlite_db.h"
#include "server/store/sqlite_store.h"

namespace {

using namespace uwbfuse;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// One million; UWBFUSE_BENCH_STORE_FIXES overrides it for profiling runs (callgrind on 1M rows
// takes a quarter of an hour), not for reported numbers.
const int kFixes = [] {
  const char* v = std::getenv("UWBFUSE_BENCH_STORE_FIXES");
  return v && std::atoi(v) >= 30'000 ? std::atoi(v) : 1'000'000;  // the page bench needs 20 pages
}();
constexpr int kTags = 10;               // x 2 sources = 20 streams
constexpr std::int64_t kStartTs = 1'765'584'000'000;  // epoch ms
constexpr std::int64_t kStepMs = 5;     // 200 fixes/s over all streams: 10 tags at 10 Hz, both sources
constexpr int kPageRows = 1000;
constexpr int kPages = 400;

// "T0".."T9" (appended, not "T" + to_string, which trips GCC 12's -Wrestrict false positive)
std::string tag_name(int i) {
  std::string name = "T";
  name += std::to_string(i);
  return name;
}

// CPU time of the calling thread, s: on a machine shared with other work this is what the code
// itself costs, where wall time also counts waiting for a core.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// CPU time of the whole process, s: a pipelined CSV export's reader thread included (the store's
// own threads are idle while the export runs).
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

struct CsvRates {
  double wall = 0;  // rows/s
  double cpu = 0;   // rows per CPU second of the process
  // Resident memory after the last of the three exports minus after the first, KiB: the first
  // one warms SQLite's page cache and the chunk buffer; constant memory is a growth near zero.
  long rss_growth_kib = 0;
};

struct StorageFixture {
  fs::path dir;
  std::unique_ptr<server::store::Store> store;
  std::int64_t run = 0;
  double fixes_per_s = 0;
  std::optional<std::pair<double, double>> page_ms;  // p50, p99 wall time, computed once
  double page_cpu_p99_ms = 0;                        // p99 thread CPU time
  std::optional<CsvRates> csv_pipelined, csv_serial; // computed once each

  StorageFixture() {
    dir = fs::temp_directory_path() / ("uwbfuse-bench-storage-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    server::store::StoreOptions o;
    o.path = (dir / "bench.db").string();
    store = std::make_unique<server::store::SqliteStore>(o);
    run = store->begin_run("bench", kStartTs, "{}");
    const auto t0 = Clock::now();
    for (int i = 0; i < kFixes; ++i) {
      server::FixRecord f;
      f.run_id = run;
      f.tag = tag_name(i % kTags);
      f.source = (i / kTags) % 2 ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
      f.t = i * (kStepMs / 1000.0);
      f.ts_ms = kStartTs + i * kStepMs;
      f.p = {0.3 + 0.6 * ((i % 97) / 97.0), 0.3 + 0.6 * ((i % 89) / 89.0), 0.3};
      f.sxx = 1e-3;
      f.syy = 1.2e-3;
      f.szz = 1e-6;
      f.sxy = 1e-5;
      f.v = {0.01, -0.02, 0.0};
      f.ref_point = 1 + (i / 3000) % 9;
      f.err = 0.01 + 0.001 * (i % 50);
      store->submit(std::move(f));
    }
    store->flush();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    const auto c = store->counters();
    if (c.written_fixes != static_cast<std::uint64_t>(kFixes) || c.dropped_rows != 0)
      throw std::runtime_error("storage bench: " + std::to_string(c.written_fixes) + " of " +
                               std::to_string(kFixes) + " fixes written (" + c.last_error + ")");
    fixes_per_s = kFixes / s;
  }
  ~StorageFixture() {
    store.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

StorageFixture& fixture() {
  static StorageFixture f;
  return f;
}

server::HttpRequest get(const std::string& path, std::vector<std::pair<std::string, std::string>> query) {
  server::HttpRequest r;
  r.method = "GET";
  r.path = path;
  r.query = std::move(query);
  return r;
}

std::pair<double, double> page_latencies() {
  auto& fx = fixture();
  if (fx.page_ms) return *fx.page_ms;
  server::api::RestApi api(*fx.store, [] { return nlohmann::json{{"status", "ok"}}; });
  std::mt19937_64 rng(5);
  // Start times that leave at least one full page after them in every filter shape (a tag's fixes
  // are 1/10 of all rows, a tag and source 1/20).
  const std::int64_t last_start = kStartTs + (kFixes - 20 * kPageRows - 1) * kStepMs;
  std::uniform_int_distribution<std::int64_t> start(kStartTs, last_start);
  std::vector<double> ms, cpu_ms;
  ms.reserve(kPages);
  cpu_ms.reserve(kPages);
  for (int i = 0; i < kPages; ++i) {
    const std::string tag = tag_name(i % kTags);
    std::vector<std::pair<std::string, std::string>> q{{"from", std::to_string(start(rng))},
                                                       {"limit", std::to_string(kPageRows)}};
    switch (i % 4) {
      case 0: break;                                          // fixes_ts
      case 1: q.emplace_back("tag", tag); break;              // fixes_tag_ts
      case 2: q.emplace_back("tag", tag); q.emplace_back("source", "fused"); break;  // fixes_tag_source_ts
      case 3: q.emplace_back("run", std::to_string(fx.run)); break;                  // fixes_run_ts
    }
    const auto req = get("/api/v1/fixes", std::move(q));
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_s();
    const auto res = api.handle(req);
    cpu_ms.push_back((thread_cpu_s() - c0) * 1000.0);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (res.status != 200) throw std::runtime_error("history page: HTTP " + std::to_string(res.status) + " " + res.body);
    if (i < 8 && nlohmann::json::parse(res.body)["fixes"].size() != static_cast<std::size_t>(kPageRows))
      throw std::runtime_error("history page: not a full page");
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  const auto at = [](const std::vector<double>& v, double p) { return v[static_cast<std::size_t>(p * (v.size() - 1) + 0.5)]; };
  fx.page_ms = std::pair{at(ms, 0.50), at(ms, 0.99)};
  fx.page_cpu_p99_ms = at(cpu_ms, 0.99);
  return *fx.page_ms;
}

bench::Result fixes_per_s() { return {"store_fixes_per_s", fixture().fixes_per_s, "fixes/s"}; }
bench::Result page_p50() { return {"store_history_page_p50_ms", page_latencies().first, "ms"}; }
bench::Result page_p99() { return {"store_history_page_p99_ms", page_latencies().second, "ms"}; }
bench::Result page_cpu_p99() {
  page_latencies();
  return {"store_history_page_p99_cpu_ms", fixture().page_cpu_p99_ms, "ms"};
}

// One CSV export of all rows, drained chunk by chunk as the network layer does, best of 3.
// Pipelined: through the REST handler (GET /api/v1/fixes.csv, the server's path). Serial: a
// FixCsvCursor in serial mode on the same file, same chunk size (the Store's default).
CsvRates csv_rates(server::store::CsvExportMode mode) {
  using server::store::FixCsvCursor;
  auto& fx = fixture();
  server::api::RestApi api(*fx.store, [] { return nlohmann::json{{"status", "ok"}}; });
  std::uint64_t bytes = 0;
  double best_cpu_s = 1e300;
  std::vector<long> rss_after;
  const double s = bench::best_of(3, [&] {
    const double c0 = process_cpu_s();
    std::string body;
    std::function<bool(std::string&)> next_chunk;
    if (mode == server::store::CsvExportMode::Pipelined) {
      auto res = api.handle(get("/api/v1/fixes.csv", {}));
      if (res.status != 200 || !res.next_chunk) throw std::runtime_error("csv export: HTTP " + std::to_string(res.status));
      body = std::move(res.body);
      next_chunk = std::move(res.next_chunk);
    } else {
      auto cursor = std::make_shared<FixCsvCursor>(fx.store->path(), server::store::FixFilter{}, 1000, std::nullopt,
                                                   nullptr, mode);
      body = FixCsvCursor::header();
      next_chunk = [cursor](std::string& out) { return cursor->next(out); };
    }
    std::string chunk;
    std::uint64_t lines = static_cast<std::uint64_t>(std::count(body.begin(), body.end(), '\n'));
    bytes = body.size();
    for (;;) {
      chunk.clear();  // the network layer sends each chunk and reuses the buffer
      if (!next_chunk(chunk)) break;
      bytes += chunk.size();
      lines += static_cast<std::uint64_t>(std::count(chunk.begin(), chunk.end(), '\n'));
    }
    if (lines != static_cast<std::uint64_t>(kFixes) + 1)
      throw std::runtime_error("csv export: " + std::to_string(lines) + " lines, expected header + " +
                               std::to_string(kFixes));
    next_chunk = nullptr;  // the cursor (and a pipelined one's reader thread) ends inside the timing
    best_cpu_s = std::min(best_cpu_s, process_cpu_s() - c0);
    rss_after.push_back(bench::rss_kib(getpid()));
  });
  bench::keep(static_cast<double>(bytes));
  return {kFixes / s, kFixes / best_cpu_s, rss_after.back() - rss_after.front()};
}

const CsvRates& csv(server::store::CsvExportMode mode) {
  auto& slot = mode == server::store::CsvExportMode::Pipelined ? fixture().csv_pipelined : fixture().csv_serial;
  if (!slot) slot = csv_rates(mode);
  return *slot;
}

using server::store::CsvExportMode;
bench::Result csv_rows_per_s() { return {"store_csv_rows_per_s", csv(CsvExportMode::Pipelined).wall, "rows/s"}; }
bench::Result csv_rows_per_cpu_s() { return {"store_csv_rows_per_cpu_s", csv(CsvExportMode::Pipelined).cpu, "rows/s"}; }
bench::Result csv_rss_growth_kib() {
  return {"store_csv_rss_growth_kib", static_cast<double>(csv(CsvExportMode::Pipelined).rss_growth_kib), "KiB"};
}
bench::Result csv_serial_rows_per_s() { return {"store_csv_serial_rows_per_s", csv(CsvExportMode::Serial).wall, "rows/s"}; }
bench::Result csv_serial_rows_per_cpu_s() {
  return {"store_csv_serial_rows_per_cpu_s", csv(CsvExportMode::Serial).cpu, "rows/s"};
}

bench::Result prune_step_ms() {
  auto& fx = fixture();
  fx.store->flush();
  server::store::Db db(fx.store->path(), SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX);
  sqlite3_busy_timeout(db.raw(), 5000);
  server::store::RetentionOptions r;
  r.fixes.max_age_days = 1;  // every bench fix is older (made in Dec 2025 at 200 fixes/s)
  // batch_rows: the default, as serve uses it.
  server::store::Pruner pruner(db, r);
  constexpr int kSteps = 20;
  const std::int64_t now = kStartTs + 400LL * 86'400'000;
  double total_ms = 0;
  for (int i = 0; i < kSteps; ++i) {
    const auto t0 = Clock::now();
    const auto res = pruner.step(now);
    total_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (res.fixes != r.batch_rows) throw std::runtime_error("prune step deleted " + std::to_string(res.fixes) + " rows");
  }
  return {"store_prune_step_ms", total_ms / kSteps, "ms"};
}

const bool registered = bench::add("store_fixes_per_s", fixes_per_s) &&
                        bench::add("store_history_page_p50_ms", page_p50) &&
                        bench::add("store_history_page_p99_ms", page_p99) &&
                        bench::add("store_history_page_p99_cpu_ms", page_cpu_p99) &&
                        bench::add("store_csv_rows_per_s", csv_rows_per_s) &&
                        bench::add("store_csv_rows_per_cpu_s", csv_rows_per_cpu_s) &&
                        bench::add("store_csv_rss_growth_kib", csv_rss_growth_kib) &&
                        bench::add("store_csv_serial_rows_per_s", csv_serial_rows_per_s) &&
                        bench::add("store_csv_serial_rows_per_cpu_s", csv_serial_rows_per_cpu_s) &&
                        bench::add("store_prune_step_ms", prune_step_ms);

}  // namespace
