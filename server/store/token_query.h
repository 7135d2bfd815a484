#pragma once
// The API-token reads of both stores (sqlite_store_admin.cpp, postgres/pg_store_site.cpp): their
// SQL (`?N` placeholders) and the row decoder, through either engine's statement.
#include <string_view>

#include "server/store/store.h"

namespace uwbfuse::server::store {

// Equality on the UNIQUE column, so both engines answer from its index (migration 002 for SQLite,
// postgresql/001 for PostgreSQL) instead of reading every token.
inline constexpr std::string_view kTokenByHashSql =
    "SELECT id, name, role, hash, created_ts, last_used_ts, revoked FROM api_tokens WHERE hash = ?1";

inline constexpr std::string_view kTokensSql =
    "SELECT id, name, role, hash, created_ts, last_used_ts, revoked FROM api_tokens "
    "WHERE (?1 = 0 OR revoked = 0) ORDER BY id LIMIT ?2";

// One row of either query (the statement is on that row).
template <class Stmt>
TokenRecord read_token_row(Stmt& s) {
  return {s.i64(0), s.text(1), s.text(2), s.text(3), s.i64(4), s.opt_i64(5), s.i64(6) != 0};
}

}  // namespace uwbfuse::server::store
