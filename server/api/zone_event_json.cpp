#include "server/api/zone_event_json.h"

#include "server/store/zone_polygon_text.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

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
  return {{"id", z.id}, {"name", z.name}, {"polygon", store::polygon_json(z.polygon)},
          {"z_min", optional_number(z.z_min)}, {"z_max", optional_number(z.z_max)}};
}

}  // namespace uwbfuse::server::api
