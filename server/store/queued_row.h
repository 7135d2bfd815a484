#pragma once
// A row waiting on a store's write queue: a fix, a raw measurement line, or a zone event. Both
// stores queue these and commit them in batches from one writer thread.
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include "server/store/fix_record.h"
#include "server/zones/zone_tracker.h"

namespace uwbfuse::server::store {

struct MeasurementRow {
  std::int64_t run;
  double t;
  std::int64_t ts;  // epoch ms when submitted
  std::string kind, tag, line;
};

using QueuedRow = std::variant<FixRecord, MeasurementRow, zones::ZoneEvent>;

// A recording line is a few hundred bytes; anything this long is garbage, not a measurement.
inline constexpr std::size_t kMaxMeasurementLine = 64 * 1024;

}  // namespace uwbfuse::server::store
