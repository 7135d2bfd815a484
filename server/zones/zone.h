#pragma once
// A zone as an admin defines it (PUT /api/v1/zones, docs/api.md "Zones") and the set the server
// detects enter/exit events against.
#include <optional>
#include <string>
#include <vector>

#include "server/zones/zone_geometry.h"

namespace uwbfuse::zones {

inline constexpr std::size_t kMaxZones = 64;           // per site
inline constexpr std::size_t kMaxZoneVertices = 256;   // per outline
inline constexpr double kDefaultDwellS = 1.0;          // s
inline constexpr double kMaxDwellS = 3600.0;           // s

struct Zone {
  std::string id;                 // 1..64 of A-Z a-z 0-9 _ - . :
  std::string name;               // for people
  Polygon polygon;                // metres, on the plan
  std::optional<double> z_min;    // metres; unset: no floor
  std::optional<double> z_max;    // metres; unset: no ceiling
  bool operator==(const Zone&) const = default;
  // Same outline and height bounds: a PUT keeps the occupants of such a zone (a rename does not matter).
  bool same_space(const Zone& o) const { return polygon == o.polygon && z_min == o.z_min && z_max == o.z_max; }
};

struct ZoneSet {
  double dwell_s = kDefaultDwellS;  // s on the run's clock a tag must stay on the new side
  std::vector<Zone> zones;
};

// Whether (x, y, z) in metres is in the zone: inside or on its outline, and within its height
// bounds (inclusive).
inline bool contains(const Zone& zone, double x, double y, double z) {
  if (zone.z_min && z < *zone.z_min) return false;
  if (zone.z_max && z > *zone.z_max) return false;
  return point_in_polygon(zone.polygon, {x, y});
}

}  // namespace uwbfuse::zones
