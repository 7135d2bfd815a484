#pragma once
// The zone event object of docs/api.md ("Zones"), built in one place for REST and WebSocket, and
// the zone object.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/zones/zone.h"
#include "server/zones/zone_tracker.h"

namespace uwbfuse::server::api {

// {"id":3,"run":1,"tag":"T0","zone":"dock","event":"enter","t":12.3,"ts":1765584012300}; "id" only when given.
nlohmann::json zone_event_to_json(const zones::ZoneEvent& e, std::optional<std::int64_t> id = std::nullopt);
// The WebSocket message: the event without id, plus "type":"zone". Serialized compactly.
std::string zone_event_message(const zones::ZoneEvent& e);
// {"id","name","polygon":[[x,y],...],"z_min","z_max"} (metres; unset bounds null).
nlohmann::json zone_to_json(const zones::Zone& z);

}  // namespace uwbfuse::server::api
