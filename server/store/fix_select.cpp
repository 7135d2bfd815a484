#include "server/store/fix_select.h"

#include <limits>

#include "server/store/fix_quality.h"
#include "server/store/fix_query.h"

namespace uwbfuse::server::store {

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
    : filter_(std::move(filter)), max_id_(max_id), stmt_(db.prepare(fix_select_sql(filter_, max_id_.has_value()))) {}

int FixSelect::read(std::optional<FixKey> after, int limit,
                    const std::function<void(const StoredFix&)>& on_row) {
  return read_rows(after, limit, [&](const Stmt& s) { on_row(read_fix_row(s)); });
}

int FixSelect::read_rows(std::optional<FixKey> after, int limit, const std::function<void(const Stmt&)>& on_row) {
  struct ResetOnExit {
    Stmt& s;
    ~ResetOnExit() { s.reset(); }
  } guard{stmt_};
  bind_fix_select(stmt_, filter_, after, max_id_, limit);
  int n = 0;
  while (stmt_.step()) {
    on_row(stmt_);
    ++n;
  }
  last_vm_steps_ = sqlite3_stmt_status(stmt_.raw(), SQLITE_STMTSTATUS_VM_STEP, 1);
  return n;
}

}  // namespace uwbfuse::server::store
