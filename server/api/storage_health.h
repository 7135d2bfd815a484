#pragma once
// The `storage` section of GET /api/v1/health (docs/api.md) beside its counts and sizes (those are
// the store's registered metrics, server/store/store_metrics.h): the engine, path, state, the age
// of the last commit, retention's settings and the full-disk alarm.
#include <nlohmann/json.hpp>
#include <string>

#include "server/store/store.h"

namespace uwbfuse::server::api {

nlohmann::json storage_health(const store::Store& store, const store::StoreCounters& c);

// "ok" stays "ok" only while the store is; "error", "full" and a run start/end held back by a
// full disk make the whole server "degraded".
bool storage_degrades_health(const store::StoreCounters& c);
// Why, in words with what to do, when storage_degrades_health(c).
std::string storage_degraded_reason(const store::StoreCounters& c);

}  // namespace uwbfuse::server::api
