#pragma once
// The store's counters and gauges (/metrics uwbfuse_store_*, uwbfuse_fixes_total, and the numbers
// of /api/v1/health "storage"), from one StoreCounters snapshot.
#include "server/obs/metric.h"
#include "server/store/store.h"

namespace uwbfuse::server::store {

void collect_store(const StoreCounters& c, obs::Samples& s);

}  // namespace uwbfuse::server::store
