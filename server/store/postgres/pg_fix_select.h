#pragma once
// A row of the fixes query (fix_query.h) as PostgreSQL returns it, for PgStore's JSON pages and
// its CSV export.
#include <optional>
#include <string>

#include "server/store/fix_filter.h"
#include "server/store/postgres/pg_conn.h"

namespace uwbfuse::server::store {

StoredFix pg_read_fix_row(const pg::Stmt& s);

}  // namespace uwbfuse::server::store
