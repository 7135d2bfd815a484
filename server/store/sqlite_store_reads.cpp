#include "server/store/sqlite_store.h"

#include <algorithm>

#include "server/store/stat_query.h"

// The SQLite engine's history reads (REST and CSV): on the read connection (a CSV export on a cursor's own one),
// never the writer's, so a long read does not hold up the writer thread (WAL lets both run at once).
namespace uwbfuse::server::store {

FixPage SqliteStore::fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit) {
  limit = std::max(limit, 1);
  FixPage page;
  std::lock_guard lk(read_mu_);
  FixSelect sel(*read_db_, filter);
  // One row more than asked tells whether another page follows, so the last page says so.
  sel.read(after, limit + 1, [&](const StoredFix& r) { page.fixes.push_back(r); });
  if (static_cast<int>(page.fixes.size()) > limit) {
    page.fixes.pop_back();
    page.next = page.fixes.back().key();
  }
  return page;
}

std::unique_ptr<FixCsvExport> SqliteStore::open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after,
                                                   int rows_per_chunk) {
  // Check-then-open can overshoot by the number of racing callers; the limit is a resource guard,
  // not an exact quota.
  if (*open_exports_ >= opt_.max_csv_exports) return nullptr;
  return std::make_unique<FixCsvCursor>(opt_.path, filter, rows_per_chunk, after, open_exports_);
}

std::vector<StoredFix> SqliteStore::last_fixes() {
  std::vector<StoredFix> out;
  std::lock_guard lk(read_mu_);
  // Distinct tags by skip-scan over fixes_tag_ts: one index seek per tag, not a table scan.
  auto tags = read_db_->prepare(
      "WITH RECURSIVE tags(tag) AS (SELECT MIN(tag) FROM fixes UNION ALL "
      "SELECT (SELECT MIN(tag) FROM fixes WHERE tag > tags.tag) FROM tags WHERE tags.tag IS NOT NULL) "
      "SELECT tag FROM tags WHERE tag IS NOT NULL LIMIT 1000");
  auto last = read_db_->prepare(std::string("SELECT ") + kFixSelectColumns +
                                " FROM fixes WHERE tag = ?1 AND source = ?2 ORDER BY ts DESC, id DESC LIMIT 1");
  while (tags.step()) {
    const std::string tag = tags.text(0);
    for (auto src : {fusion::FixSource::Uwb, fusion::FixSource::Fused}) {
      last.bind(1, std::string_view(tag)).bind(2, std::string_view(fusion::to_string(src)));
      if (last.step()) out.push_back(read_fix_row(last));
      last.reset();
    }
  }
  return out;
}

std::vector<StoredReferencePoint> SqliteStore::reference_points() {
  std::vector<StoredReferencePoint> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, name, x, y, z FROM reference_points ORDER BY ord, id");
  while (s.step()) out.push_back({s.i64(0), {s.text(1), {s.f64(2), s.f64(3), s.f64(4)}}});
  return out;
}

namespace {
RunInfo read_run(const Stmt& s) {
  return {s.i64(0), s.text(1), s.i64(2), s.opt_i64(3), s.text(4)};
}
}  // namespace

std::vector<RunInfo> SqliteStore::runs(int max_runs) {
  std::vector<RunInfo> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "SELECT * FROM (SELECT id, name, started_ts, stopped_ts, config FROM runs ORDER BY id DESC LIMIT ?1) "
      "ORDER BY id");
  s.bind(1, std::max(max_runs, 0));
  while (s.step()) out.push_back(read_run(s));
  return out;
}

std::optional<RunInfo> SqliteStore::run(std::int64_t id) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, name, started_ts, stopped_ts, config FROM runs WHERE id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_run(s);
}

std::optional<std::int64_t> SqliteStore::latest_run() {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT MAX(id) FROM runs");
  s.step();
  return s.opt_i64(0);
}

std::uint64_t SqliteStore::for_each_recording_line(std::int64_t run_id,
                                             const std::function<void(std::string_view)>& out) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT line FROM measurements WHERE run = ?1 ORDER BY id");
  s.bind(1, run_id);
  std::uint64_t rows = 0;
  while (s.step()) {
    out(s.text(0));
    ++rows;
  }
  return rows;
}

std::vector<StatRow> SqliteStore::stats(std::int64_t run_id) {
  std::vector<StatRow> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(kRunStatsSql);
  s.bind(1, run_id);
  while (s.step()) out.push_back(read_stat_row(s));
  return out;
}

}  // namespace uwbfuse::server::store
