#pragma once
// The statistics query of both stores (sqlite_store_reads.cpp, postgres/pg_store_reads.cpp): its
// SQL and the decoder of its rows, through either engine's statement (the two have the same bind
// and column calls).
#include <cstddef>

#include "server/store/store.h"

namespace uwbfuse::server::store {

// ?1 = the run; overall (ref_point 0) first, then by point and source.
inline constexpr const char* kRunStatsSql =
    "SELECT ref_point, source, n, mean, max, rmse, std, cep50, cep95, updated_ts FROM stats "
    "WHERE run = ?1 ORDER BY ref_point, source";

template <class Statement>
StatRow read_stat_row(const Statement& s) {
  StatRow r;
  r.ref_point = s.i64(0);
  r.source = s.text(1) == "fused" ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
  r.summary.n = static_cast<std::size_t>(s.i64(2));
  r.summary.mean = s.f64(3);
  r.summary.max = s.f64(4);
  r.summary.rmse = s.f64(5);
  r.summary.std = s.f64(6);
  r.summary.cep50 = s.f64(7);
  r.summary.cep95 = s.f64(8);
  r.updated_ts = s.i64(9);
  return r;
}

}  // namespace uwbfuse::server::store
