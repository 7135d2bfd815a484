#include "server/store/postgres/pg_store.h"

#include <algorithm>

#include "server/store/fix_query.h"
#include "server/store/postgres/pg_fix_csv.h"
#include "server/store/stat_query.h"

// The PostgreSQL engine's history reads (REST and CSV), on the read connection (a CSV export on a
// cursor's own one), never the writer's.
namespace uwbfuse::server::store {
namespace {

using pg::Conn;
using pg::Stmt;

RunInfo read_run(const Stmt& s) { return {s.i64(0), s.text(1), s.i64(2), s.opt_i64(3), s.text(4)}; }

}  // namespace


FixPage PgStore::fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit) {
  limit = std::max(limit, 1);
  return with_read([&](Conn& c) {
    FixPage page;
    auto s = c.prepare(fix_select_sql(filter, false));
    bind_fix_select(s, filter, after, std::nullopt, limit + 1);
    while (s.step()) page.fixes.push_back(read_fix_row(s));
    if (static_cast<int>(page.fixes.size()) > limit) {
      page.fixes.pop_back();
      page.next = page.fixes.back().key();
    }
    return page;
  });
}

std::unique_ptr<FixCsvExport> PgStore::open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after,
                                                      int rows_per_chunk) {
  if (*open_exports_ >= opt_.max_csv_exports) return nullptr;
  return std::make_unique<PgFixCsvCursor>(opt_.path, filter, rows_per_chunk, after, open_exports_);
}

std::vector<StoredFix> PgStore::last_fixes() {
  return with_read([&](Conn& c) {
    std::vector<StoredFix> out;
    // Distinct tags by a recursive skip-scan of fixes_tag_ts, one index probe per tag, then the
    // newest fix per (tag, source) by a backward probe of fixes_tag_source_ts.
    auto s = c.prepare(std::string(
        "WITH RECURSIVE tags(tag) AS (SELECT MIN(tag) FROM fixes UNION ALL "
        "SELECT (SELECT MIN(tag) FROM fixes WHERE tag > tags.tag) FROM tags WHERE tags.tag IS NOT NULL) "
        "SELECT l.* FROM (SELECT tag FROM tags WHERE tag IS NOT NULL LIMIT 1000) AS t "
        "CROSS JOIN (VALUES ('uwb'), ('fused')) AS src(source) "
        "CROSS JOIN LATERAL (SELECT ") + kFixSelectColumns +
        " FROM fixes WHERE fixes.tag = t.tag AND fixes.source = src.source ORDER BY ts DESC, id DESC LIMIT 1) AS l "
        "ORDER BY l.tag, CASE l.source WHEN 'uwb' THEN 0 ELSE 1 END");
    while (s.step()) out.push_back(read_fix_row(s));
    return out;
  });
}

std::vector<StoredReferencePoint> PgStore::reference_points() {
  return with_read([&](Conn& c) {
    std::vector<StoredReferencePoint> out;
    auto s = c.prepare("SELECT id, name, x, y, z FROM reference_points ORDER BY ord, id");
    while (s.step()) out.push_back({s.i64(0), {s.text(1), {s.f64(2), s.f64(3), s.f64(4)}}});
    return out;
  });
}

std::vector<RunInfo> PgStore::runs(int max_runs) {
  return with_read([&](Conn& c) {
    std::vector<RunInfo> out;
    auto s = c.prepare(
        "SELECT * FROM (SELECT id, name, started_ts, stopped_ts, config FROM runs ORDER BY id DESC LIMIT ?1) AS r "
        "ORDER BY id");
    s.bind(1, std::max(max_runs, 0));
    while (s.step()) out.push_back(read_run(s));
    return out;
  });
}

std::optional<RunInfo> PgStore::run(std::int64_t id) {
  return with_read([&](Conn& c) -> std::optional<RunInfo> {
    auto s = c.prepare("SELECT id, name, started_ts, stopped_ts, config FROM runs WHERE id = ?1");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return read_run(s);
  });
}

std::optional<std::int64_t> PgStore::latest_run() {
  return with_read([&](Conn& c) {
    auto s = c.prepare("SELECT MAX(id) FROM runs");
    s.step();
    return s.opt_i64(0);
  });
}

std::uint64_t PgStore::for_each_recording_line(std::int64_t run_id, const std::function<void(std::string_view)>& out) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("SELECT line FROM measurements WHERE run = ?1 ORDER BY id");
    s.bind(1, run_id).stream();
    std::uint64_t rows = 0;
    while (s.step()) {
      out(s.view(0));
      ++rows;
    }
    return rows;
  });
}

std::vector<StatRow> PgStore::stats(std::int64_t run_id) {
  return with_read([&](Conn& c) {
    std::vector<StatRow> out;
    auto s = c.prepare(kRunStatsSql);
    s.bind(1, run_id);
    while (s.step()) out.push_back(read_stat_row(s));
    return out;
  });
}

}  // namespace uwbfuse::server::store
