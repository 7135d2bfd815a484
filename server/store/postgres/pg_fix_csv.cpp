#include "server/store/postgres/pg_fix_csv.h"

#include <algorithm>

#include "server/store/fixes_csv.h"
#include "server/store/fix_query.h"

namespace uwbfuse::server::store {

PgFixCsvCursor::PgFixCsvCursor(const std::string& uri, FixFilter filter, int rows_per_chunk,
                               std::optional<FixKey> after, std::shared_ptr<std::atomic<int>> open_count)
    : open_count_(std::move(open_count)),
      conn_(uri),
      filter_(std::move(filter)),
      sql_(fix_select_sql(filter_, true)),
      rows_per_chunk_(std::max(rows_per_chunk, 1)),
      after_(after) {
  auto s = conn_.prepare("SELECT COALESCE(MAX(id), 0) FROM fixes");
  s.step();
  max_id_ = s.i64(0);
  if (open_count_) ++*open_count_;
}

PgFixCsvCursor::~PgFixCsvCursor() {
  if (open_count_) --*open_count_;
}

bool PgFixCsvCursor::next(std::string& out) {
  if (done_) return false;
  int n = 0;
  try {
    auto s = conn_.prepare(sql_);
    bind_fix_select(s, filter_, after_, max_id_, rows_per_chunk_);
    while (s.step()) {
      const StoredFix f = read_fix_row(s);
      append_csv_row(out, kExportColumns, f.fix, f.id);
      after_ = f.key();
      ++n;
    }
  } catch (...) {
    done_ = true;
    throw;
  }
  rows_ += static_cast<std::uint64_t>(n);
  if (n < rows_per_chunk_) done_ = true;
  return n > 0;
}

}  // namespace uwbfuse::server::store
