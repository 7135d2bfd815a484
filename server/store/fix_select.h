#pragma once
// The one fixes query both the JSON pages and the CSV export use: equality filters, a ts range,
// keyset pagination on (ts, id), oldest first. Built once as a prepared statement for the filter
// shape, so each page or chunk is a bind + a bounded index range scan.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "server/store/fix_filter.h"
#include "server/store/fix_query.h"
#include "server/store/fix_record.h"
#include "server/store/sqlite_db.h"

namespace uwbfuse::server::store {

class FixSelect {
 public:
  // `max_id` (optional) freezes the selection to rows that existed when it was taken, so an export
  // running while the writer appends ends instead of chasing new rows.
  FixSelect(const Db& db, FixFilter filter, std::optional<std::int64_t> max_id = std::nullopt);

  // Reads at most `limit` rows after `after` (from the start when empty) and calls `on_row` for
  // each, in (ts, id) order. Returns the number of rows read. The statement is reset before
  // returning, so no read transaction stays open between calls (the WAL can checkpoint).
  int read(std::optional<FixKey> after, int limit, const std::function<void(const StoredFix&)>& on_row);
  // The same read, handing `on_row` the statement positioned on each row (columns as in
  // kFixSelectColumns, see FixSelectColumn) rather than a decoded StoredFix: for the CSV export,
  // which formats the columns straight from SQLite.
  int read_rows(std::optional<FixKey> after, int limit, const std::function<void(const Stmt&)>& on_row);
  // SQLite virtual-machine steps the last read() took: proportional to the index entries it
  // visited, so a test can check that a page costs its own size, not its distance from the start.
  int last_read_vm_steps() const { return last_vm_steps_; }

 private:
  FixFilter filter_;
  std::optional<std::int64_t> max_id_;
  Stmt stmt_;
  int last_vm_steps_ = 0;
};

}  // namespace uwbfuse::server::store
