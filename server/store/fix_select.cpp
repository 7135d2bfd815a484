#include "server/store/fix_select.h"

#include <limits>

#include "server/store/fix_quality.h"

namespace uwbfuse::server::store {
namespace {

std::string build_sql(const FixFilter& f, bool has_max_id) {
  // Equality filters first so SQLite picks the matching (…, ts, id) index and reads it in order.
  // `from` is not a term of its own: read() folds it into the (ts, id) lower bound, because with
  // two lower bounds on ts SQLite seeks on the row value and filters the other, which made a page
  // far into the table scan every row before `from` (80 ms at one million rows).
  std::string sql = std::string("SELECT ") + kFixSelectColumns + " FROM fixes WHERE (ts, id) > (?1, ?2)";
  if (f.run) sql += " AND run = ?3";
  if (f.tag) sql += " AND tag = ?4";
  if (f.source) sql += " AND source = ?5";
  if (f.to_ts) sql += " AND ts <= ?7";
  if (has_max_id) sql += " AND id <= ?8";
  sql += " ORDER BY ts, id LIMIT ?9";
  return sql;
}

}  // namespace

StoredFix read_fix_row(const Stmt& s) {
  StoredFix row;
  row.id = s.i64(0);
  FixRecord& f = row.fix;
  f.run_id = s.i64(1);
  f.tag = s.text(2);
  f.source = s.text(3) == "fused" ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
  f.t = s.f64(4);
  f.ts_ms = s.i64(5);
  f.p = {s.f64(6), s.f64(7), s.f64(8)};
  f.sxx = s.f64(9);
  f.syy = s.f64(10);
  f.szz = s.f64(11);
  f.sxy = s.f64(12);
  f.v = {s.f64(13), s.f64(14), s.f64(15)};
  f.ref_point = s.is_null(16) ? -1 : s.i64(16);
  f.err = s.f64(17);
  f.quality = stored_fix_quality(reinterpret_cast<const char*>(sqlite3_column_text(s.raw(), kColQuality)));
  return row;
}

FixSelect::FixSelect(const Db& db, FixFilter filter, std::optional<std::int64_t> max_id)
    : filter_(std::move(filter)), max_id_(max_id), stmt_(db.prepare(build_sql(filter_, max_id_.has_value()))) {}

int FixSelect::read(std::optional<FixKey> after, int limit,
                    const std::function<void(const StoredFix&)>& on_row) {
  return read_rows(after, limit, [&](const Stmt& s) { on_row(read_fix_row(s)); });
}

int FixSelect::read_rows(std::optional<FixKey> after, int limit, const std::function<void(const Stmt&)>& on_row) {
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
  struct ResetOnExit {
    Stmt& s;
    ~ResetOnExit() { s.reset(); }
  } guard{stmt_};
  // Start strictly after max(after, (from, kMin)): (ts, id) > (from, kMin) is ts >= from.
  FixKey lower = after.value_or(FixKey{kMin, kMin});
  if (filter_.from_ts && lower.ts < *filter_.from_ts) lower = {*filter_.from_ts, kMin};
  stmt_.bind(1, lower.ts).bind(2, lower.id);
  if (filter_.run) stmt_.bind(3, *filter_.run);
  if (filter_.tag) stmt_.bind(4, std::string_view(*filter_.tag));
  if (filter_.source) stmt_.bind(5, std::string_view(fusion::to_string(*filter_.source)));
  if (filter_.to_ts) stmt_.bind(7, *filter_.to_ts);
  if (max_id_) stmt_.bind(8, *max_id_);
  stmt_.bind(9, limit);
  int n = 0;
  while (stmt_.step()) {
    on_row(stmt_);
    ++n;
  }
  last_vm_steps_ = sqlite3_stmt_status(stmt_.raw(), SQLITE_STMTSTATUS_VM_STEP, 1);
  return n;
}

}  // namespace uwbfuse::server::store
