#include "server/store/postgres/pg_fix_select.h"

#include <limits>

#include "server/store/fix_quality.h"
#include "server/store/fix_filter.h"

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

}  // namespace uwbfuse::server::store
