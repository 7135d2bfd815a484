#pragma once
// The PostgreSQL schema's migrations: the numbered files of `<migrations>/postgresql/`, applied in
// order, each in its own transaction, tracked in the table uwbfuse_schema. Instances that start
// together on one database take turns (an advisory lock), so each file is applied once.
#include <string>

#include "server/store/postgres/pg_conn.h"

namespace uwbfuse::server::store::pg {

// `dir`: the SQLite migrations folder (StoreOptions::migrations_dir); PostgreSQL's are in its
// postgresql/ subfolder. Returns the resulting version. A failing file is rolled back and reported
// as std::runtime_error "migration <file> line <n>: <server message>"; a database newer than the
// files is refused.
int apply_migrations(Conn& conn, const std::string& dir);

}  // namespace uwbfuse::server::store::pg
