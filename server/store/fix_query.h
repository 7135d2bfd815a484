#pragma once
// The one fixes query of both stores (fix_select.cpp for SQLite, postgres/ for PostgreSQL): its SQL
// for a filter shape (`?N` placeholders), its values, and the decoder of its rows, through either
// engine's statement (the two have the same bind and column calls).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "server/store/fix_filter.h"
#include "server/store/fix_quality.h"

namespace uwbfuse::server::store {

// Equality filters first so the engine picks the matching (…, ts, id) index and reads it in order.
// `from` is not a term of its own: the binding folds it into the (ts, id) lower bound, because with
// two lower bounds on ts SQLite seeks on the row value and filters the other, so a page far into
// the table would read every row before `from`.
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

// A row of kFixSelectColumns. NULL reads as NaN (doubles) and -1 (ref_point); a source other than
// "fused" is uwb.
template <class Statement>
StoredFix read_fix_row(const Statement& s) {
  StoredFix row;
  row.id = s.i64(kColId);
  FixRecord& f = row.fix;
  f.run_id = s.i64(kColRun);
  f.tag = s.text(kColTag);
  f.source = s.text(kColSource) == "fused" ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
  f.t = s.f64(kColT);
  f.ts_ms = s.i64(kColTs);
  f.p = {s.f64(kColX), s.f64(kColY), s.f64(kColZ)};
  f.sxx = s.f64(kColSxx);
  f.syy = s.f64(kColSyy);
  f.szz = s.f64(kColSzz);
  f.sxy = s.f64(kColSxy);
  f.v = {s.f64(kColVx), s.f64(kColVy), s.f64(kColVz)};
  f.ref_point = s.is_null(kColRefPoint) ? -1 : s.i64(kColRefPoint);
  f.err = s.f64(kColErr);
  f.quality = stored_fix_quality(s.text(kColQuality).c_str());
  return row;
}

}  // namespace uwbfuse::server::store
