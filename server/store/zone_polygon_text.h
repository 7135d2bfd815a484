#pragma once
// A zone's polygon as the zones table keeps it (a JSON array [[x,y],...], m): shared by both
// stores' put_zones/zones and by the zone object of the API, which carries the same array.
#include <string>

#include <nlohmann/json.hpp>

#include "server/zones/zone.h"

namespace uwbfuse::server::store {

// [[x,y],...]
nlohmann::json polygon_json(const zones::Polygon& p);
// The polygon as stored: polygon_json, serialized.
std::string polygon_text(const zones::Polygon& p);
// Vertices that are not a pair of numbers are skipped; text that is not an array gives none.
zones::Polygon polygon_from_text(const std::string& text);

}  // namespace uwbfuse::server::store
