#pragma once
// The fixes query of fix_select.h for PostgreSQL: the same columns (kFixSelectColumns), filters
// and (ts, id) keyset order, for the JSON pages and the CSV export of PgStore.
#include <optional>
#include <string>

#include "server/store/fix_filter.h"
#include "server/store/postgres/pg_conn.h"

namespace uwbfuse::server::store {

std::string pg_fix_select_sql(const FixFilter& filter, bool has_max_id);
void pg_bind_fix_select(pg::Stmt& s, const FixFilter& filter, std::optional<FixKey> after,
                        std::optional<std::int64_t> max_id, int limit);
StoredFix pg_read_fix_row(const pg::Stmt& s);

}  // namespace uwbfuse::server::store
