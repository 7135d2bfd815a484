#pragma once
// What a fixes query selects (equality filters and a ts range), where a page continues (a key in
// (ts, id) order), and a fix as read back with its id: shared by both stores and the REST API.
#include <cstdint>
#include <optional>
#include <string>

#include "server/store/fix_record.h"

namespace uwbfuse::server::store {

struct FixFilter {
  std::optional<std::string> tag;
  std::optional<fusion::FixSource> source;
  std::optional<std::int64_t> run;
  std::optional<std::int64_t> from_ts;   // inclusive, epoch ms
  std::optional<std::int64_t> to_ts;     // inclusive, epoch ms
};

// A position in (ts, id) order: pages continue strictly after it.
struct FixKey {
  std::int64_t ts = 0;
  std::int64_t id = 0;
  bool operator==(const FixKey&) const = default;
};

struct StoredFix {
  std::int64_t id = 0;
  FixRecord fix;
  FixKey key() const { return {fix.ts_ms, id}; }
};

// The column list every fixes query selects.
inline constexpr const char* kFixSelectColumns =
    "id, run, tag, source, t, ts, x, y, z, sxx, syy, szz, sxy, vx, vy, vz, ref_point, err, quality";
// Positions in kFixSelectColumns.
enum FixSelectColumn : int { kColId, kColRun, kColTag, kColSource, kColT, kColTs, kColX, kColY, kColZ,
                             kColSxx, kColSyy, kColSzz, kColSxy, kColVx, kColVy, kColVz, kColRefPoint, kColErr,
                             kColQuality };

}  // namespace uwbfuse::server::store
