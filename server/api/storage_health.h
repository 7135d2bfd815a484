#pragma once
// The `storage` section of GET /api/v1/health (docs/api.md): the store's counters with units in
// the names, file sizes, the age of the last commit, retention and the full-disk alarm.
#include <nlohmann/json.hpp>

#include "server/store/store.h"

namespace uwbfuse::server::api {

nlohmann::json storage_health(const store::Store& store, const store::StoreCounters& c);

// "ok" stays "ok" only while the store is; "error" and "full" make the whole server "degraded".
bool storage_degrades_health(const store::StoreCounters& c);

}  // namespace uwbfuse::server::api
