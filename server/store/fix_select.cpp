#include "server/store/fix_select.h"

#include <limits>

#include "server/store/fix_quality.h"
#include "server/store/fix_query.h"

namespace uwbfuse::server::store {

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
