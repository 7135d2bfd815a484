#pragma once
// The FIX object of docs/api.md, built in one place for REST and WebSocket.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "server/store/fix_record.h"

namespace uwbfuse::server::api {

// {"id":17,"run":1,"tag":"T0","source":"fused","t":..,"ts":..,"x":..,...,"ref_point":1,"err":0.04,
//  "quality":"ok"}
// "id" only when given; ref_point and err are null when unknown; non-finite numbers are null.
nlohmann::json fix_to_json(const FixRecord& fix, std::optional<std::int64_t> id = std::nullopt);

// The WebSocket message: the FIX object without id, plus "type":"fix". Serialized compactly.
std::string fix_message(const FixRecord& fix);

// Parses "uwb" / "fused".
std::optional<fusion::FixSource> parse_fix_source(std::string_view s);

}  // namespace uwbfuse::server::api
