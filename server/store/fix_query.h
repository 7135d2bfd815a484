#pragma once
// The one fixes query of both stores (fix_select.cpp for SQLite, postgres/pg_fix_select.cpp): its
// SQL for a filter shape (`?N` placeholders) and its values, bound through either engine's
// statement (the two have the same bind calls).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "server/store/fix_filter.h"

namespace uwbfuse::server::store {

// Equality filters first so the engine picks the matching (…, ts, id) index and reads it in order.
// `from` is not a term of its own: the binding folds it into the (ts, id) lower bound, because with
// two lower bounds on ts SQLite seeks on the row value and filters the other, which made a page
// far into the table scan every row before `from` (80 ms at one million rows).
inline std::string fix_select_sql(const FixFilter& f, bool has_max_id) {
  std::string sql = std::string("SELECT ") + kFixSelectColumns + " FROM fixes WHERE (ts, id) > (?1, ?2)";
  if (f.run) sql += " AND run = ?3";
  if (f.tag) sql += " AND tag = ?4";
  if (f.source) sql += " AND source = ?5";
  if (f.to_ts) sql += " AND ts <= ?7";
  if (has_max_id) sql += " AND id <= ?8";
  sql += " ORDER BY ts, id LIMIT ?9";
  return sql;
}

// Binds the values of fix_select_sql: rows strictly after max(after, (from, min)), at most `limit`.
template <class Statement>
void bind_fix_select(Statement& s, const FixFilter& f, std::optional<FixKey> after, std::optional<std::int64_t> max_id,
                     int limit) {
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
  // (ts, id) > (from, kMin) is ts >= from.
  FixKey lower = after.value_or(FixKey{kMin, kMin});
  if (f.from_ts && lower.ts < *f.from_ts) lower = {*f.from_ts, kMin};
  s.bind(1, lower.ts).bind(2, lower.id);
  if (f.run) s.bind(3, *f.run);
  if (f.tag) s.bind(4, std::string_view(*f.tag));
  if (f.source) s.bind(5, std::string_view(fusion::to_string(*f.source)));
  if (f.to_ts) s.bind(7, *f.to_ts);
  if (max_id) s.bind(8, *max_id);
  s.bind(9, limit);
}

}  // namespace uwbfuse::server::store
