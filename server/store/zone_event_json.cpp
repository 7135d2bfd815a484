#include "server/store/zone_event_json.h"

namespace uwbfuse::server::store {
namespace {

using nlohmann::json;

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json polygon_json(const zones::Polygon& p) {
  json arr = json::array();
  for (const auto& v : p) arr.push_back({v.x, v.y});
  return arr;
}

}  // namespace

json zone_event_to_json(const zones::ZoneEvent& e, std::optional<std::int64_t> id) {
  json j = json::object();
  if (id) j["id"] = *id;
  j["run"] = e.run;
  j["tag"] = e.tag;
  j["zone"] = e.zone;
  j["event"] = e.enter ? "enter" : "exit";
  j["t"] = e.t;
  j["ts"] = e.ts;
  return j;
}

std::string zone_event_message(const zones::ZoneEvent& e) {
  json j = {{"type", "zone"}};
  j.update(zone_event_to_json(e));
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

json zone_to_json(const zones::Zone& z) {
  return {{"id", z.id}, {"name", z.name}, {"polygon", polygon_json(z.polygon)},
          {"z_min", optional_number(z.z_min)}, {"z_max", optional_number(z.z_max)}};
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
