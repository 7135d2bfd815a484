#include "server/store/zone_polygon_text.h"

namespace uwbfuse::server::store {

using nlohmann::json;

json polygon_json(const zones::Polygon& p) {
  json arr = json::array();
  for (const auto& v : p) arr.push_back({v.x, v.y});
  return arr;
}

std::string polygon_text(const zones::Polygon& p) { return polygon_json(p).dump(); }

zones::Polygon polygon_from_text(const std::string& text) {
  zones::Polygon out;
  const json arr = json::parse(text, nullptr, false);
  if (!arr.is_array()) return out;
  for (const auto& v : arr)
    if (v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number())
      out.push_back({v[0].get<double>(), v[1].get<double>()});
  return out;
}

}  // namespace uwbfuse::server::store
