#include "server/store/postgres/pg_fix_select.h"

#include <limits>

#include "server/store/fix_quality.h"
#include "server/store/fix_select.h"

namespace uwbfuse::server::store {



StoredFix pg_read_fix_row(const pg::Stmt& s) {
  StoredFix row;
  row.id = s.i64(kColId);
  FixRecord& f = row.fix;
  f.run_id = s.i64(kColRun);
  f.tag = s.text(kColTag);
  f.source = s.view(kColSource) == "fused" ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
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

std::string pg_fix_select_sql(const FixFilter& f, bool has_max_id) {
  // As fix_select.cpp: equality filters, then the (ts, id) keyset bound that `from` folds into.
  std::string sql = std::string("SELECT ") + kFixSelectColumns + " FROM fixes WHERE (ts, id) > (?1, ?2)";
  if (f.run) sql += " AND run = ?3";
  if (f.tag) sql += " AND tag = ?4";
  if (f.source) sql += " AND source = ?5";
  if (f.to_ts) sql += " AND ts <= ?7";
  if (has_max_id) sql += " AND id <= ?8";
  sql += " ORDER BY ts, id LIMIT ?9";
  return sql;
}

void pg_bind_fix_select(pg::Stmt& s, const FixFilter& f, std::optional<FixKey> after, std::optional<std::int64_t> max_id,
                        int limit) {
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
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
