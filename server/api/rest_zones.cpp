// REST handlers for zones (GET/PUT /api/v1/zones, admin to write) and their enter/exit events
// (GET /api/v1/zone-events, keyset pages like /api/v1/fixes; GET /api/v1/zone-events.csv, all of
// them streamed like /api/v1/fixes.csv). docs/api.md, "Zones".
#include <cmath>
#include <set>

#include "server/api/rest_api.h"
#include "server/api/rest_util.h"
#include "server/api/zone_event_json.h"
#include "server/store/zone_events_csv.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;
constexpr double kMaxCoordinate = 1e4;  // metres, as for anchors
constexpr std::size_t kMaxZoneName = 64;
constexpr std::size_t kMaxZoneId = 64;
constexpr const char* kExample =
    R"({"dwell_s":1,"zones":[{"id":"dock","name":"Loading dock","polygon":[[0,0],[2,0],[2,1]],"z_min":null,"z_max":null}]})";
constexpr const char* kListExample =
    R"([{"id":"dock","name":"Loading dock","polygon":[[0,0],[2,0],[2,1]],"z_min":null,"z_max":null}])";

// Zone ids travel in query strings and stream filters: the stream's tag alphabet.
bool valid_zone_id(const std::string& id) {
  if (id.empty() || id.size() > kMaxZoneId) return false;
  for (unsigned char c : id)
    if (!(std::isalnum(c) || c == '_' || c == '-' || c == '.' || c == ':')) return false;
  return true;
}

std::optional<HttpResponse> finite_number(const json& v, const std::string& where, double limit, double& out,
                                          const char* unit) {
  if (!v.is_number()) return bad_body(where + ": expected a number (" + unit + ")");
  out = v.get<double>();
  if (!std::isfinite(out) || std::abs(out) > limit)
    return bad_body(where + ": expected a finite number within +/-" + std::to_string(static_cast<long long>(limit)) + " " +
                    unit);
  return std::nullopt;
}

std::optional<HttpResponse> parse_polygon(const json& z, const std::string& where, zones::Polygon& out) {
  const std::string name = where + "polygon";
  if (!z.contains("polygon") || !z["polygon"].is_array())
    return bad_body(name + ": expected an array of at least 3 points [x, y] (metres)");
  const json& arr = z["polygon"];
  if (arr.size() > zones::kMaxZoneVertices)
    return bad_body(name + ": at most " + std::to_string(zones::kMaxZoneVertices) + " points, got " + std::to_string(arr.size()));
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string at = name + "[" + std::to_string(i) + "]";
    if (!arr[i].is_array() || arr[i].size() != 2) return bad_body(at + ": expected a point [x, y] (metres)");
    zones::Point2 p;
    if (auto e = finite_number(arr[i][0], at + "[0]", kMaxCoordinate, p.x, "m")) return e;
    if (auto e = finite_number(arr[i][1], at + "[1]", kMaxCoordinate, p.y, "m")) return e;
    out.push_back(p);
  }
  if (const auto problem = zones::outline_problem(out))
    return bad_body((problem->vertex ? name + "[" + std::to_string(*problem->vertex) + "]" : name) + ": " +
                    problem->message);
  return std::nullopt;
}

std::optional<HttpResponse> parse_bound(const json& z, const char* field, const std::string& where,
                                        std::optional<double>& out) {
  if (!z.contains(field) || z[field].is_null()) return std::nullopt;
  double v = 0;
  if (auto e = finite_number(z[field], where + field, kMaxCoordinate, v, "m, or null for no bound")) return e;
  out = v;
  return std::nullopt;
}

// The body is the zone set {"zones": [...], "dwell_s": ...} or, as issue 17 writes it, the bare
// list of zones [...]: that list is the set's "zones" with the default dwell, checked the same way
// (its messages name zones[i] as well).
std::optional<HttpResponse> parse_zone_set(const HttpRequest& req, zones::ZoneSet& out) {
  json body;
  const std::string duplicate = parse_json_body(req, body);
  if (body.is_array()) body = json{{"zones", std::move(body)}};
  if (body.is_discarded() || !body.is_object())
    return bad_body(std::string("the body must be a JSON object like ") + kExample + " or a list of zones like " +
                    kListExample);
  if (!duplicate.empty()) return duplicate_key(duplicate);
  if (auto e = unknown_fields(body, {"zones", "dwell_s"})) return e;
  if (!body.contains("zones") || !body["zones"].is_array())
    return bad_body(std::string("zones: expected an array of zones like ") + kExample);
  if (body.contains("dwell_s")) {
    const json& d = body["dwell_s"];
    if (!d.is_number() || !std::isfinite(d.get<double>()) || d.get<double>() < 0 || d.get<double>() > zones::kMaxDwellS)
      return bad_body("dwell_s: expected a number of seconds 0..3600");
    out.dwell_s = d.get<double>();
  }
  const json& arr = body["zones"];
  if (arr.size() > zones::kMaxZones)
    return bad_body("zones: at most " + std::to_string(zones::kMaxZones) + " zones, got " + std::to_string(arr.size()));
  std::set<std::string> ids;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const json& z = arr[i];
    const std::string where = "zones[" + std::to_string(i) + "].";
    if (!z.is_object()) return bad_body("zones[" + std::to_string(i) + "]: expected an object");
    if (auto e = unknown_fields(z, {"id", "name", "polygon", "z_min", "z_max"}, where)) return e;
    zones::Zone zone;
    if (!z.contains("id") || !z["id"].is_string() || !valid_zone_id(z["id"].get<std::string>()))
      return bad_body(where + "id: expected 1..64 characters of A-Z a-z 0-9 _ - . : like \"dock\"");
    zone.id = z["id"].get<std::string>();
    if (!ids.insert(zone.id).second) return bad_body(where + "id: duplicate id " + zone.id);
    if (auto e = text_field(z, "name", kMaxZoneName, zone.name, where)) return e;
    if (auto e = parse_polygon(z, where, zone.polygon)) return e;
    if (auto e = parse_bound(z, "z_min", where, zone.z_min)) return e;
    if (auto e = parse_bound(z, "z_max", where, zone.z_max)) return e;
    if (zone.z_min && zone.z_max && *zone.z_min > *zone.z_max) return bad_body(where + "z_max: below z_min");
    out.zones.push_back(std::move(zone));
  }
  return std::nullopt;
}

// The filters both event reads take: tag, zone, from, to, cursor.
std::optional<ParamError> parse_zone_event_filter(const HttpRequest& req, store::ZoneEventFilter& filter,
                                                  std::optional<store::FixKey>& after) {
  if (auto e = parse_tag_param(req, "tag", filter.tag)) return e;
  if (auto e = parse_tag_param(req, "zone", filter.zone)) return e;
  if (auto e = parse_time_range(req, filter.from_ts, filter.to_ts)) return e;
  return parse_cursor_param(req, after);
}

}  // namespace

json RestApi::zones_json(const zones::ZoneSet& set) {
  const ZoneOccupants occupants = zone_occupants_ ? zone_occupants_() : ZoneOccupants{};
  json arr = json::array();
  for (const auto& z : set.zones) {
    json j = zone_to_json(z);
    const auto it = occupants.find(z.id);
    j["occupants"] = it == occupants.end() ? json::array() : json(it->second);
    arr.push_back(std::move(j));
  }
  return {{"dwell_s", set.dwell_s}, {"zones", arr}};
}

HttpResponse RestApi::get_zones(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  return json_response(zones_json(store_.zones()));
}

HttpResponse RestApi::put_zones(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  zones::ZoneSet set;
  if (auto e = parse_zone_set(req, set)) return std::move(*e);
  store_.put_zones(set);
  if (zones_listener_) zones_listener_(set);
  return json_response(zones_json(set));
}

HttpResponse RestApi::zone_events(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {"tag", "zone", "from", "to", "limit", "cursor"})) return bad_parameter(*e);
  store::ZoneEventFilter filter;
  int limit = kDefaultFixLimit;
  std::optional<store::FixKey> after;
  if (auto e = parse_zone_event_filter(req, filter, after)) return bad_parameter(*e);
  if (auto e = parse_limit_param(req, limit)) return bad_parameter(*e);
  const auto page = store_.zone_events_page(filter, after, limit);
  json body = json::object();
  json& arr = body["events"] = json::array();
  for (const auto& e : page.events) arr.push_back(zone_event_to_json(e.event, e.id));
  body["next_cursor"] = page.next ? json(encode_cursor(*page.next)) : json(nullptr);
  return json_response(body);
}

HttpResponse RestApi::zone_events_csv(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {"tag", "zone", "from", "to", "cursor"})) {
    if (e->parameter == "limit")
      e->message = "limit does not apply to zone-events.csv, which streams every matching event; "
                   "use from/to or cursor to narrow it";
    return bad_parameter(*e);
  }
  store::ZoneEventFilter filter;
  std::optional<store::FixKey> after;
  if (auto e = parse_zone_event_filter(req, filter, after)) return bad_parameter(*e);
  auto stream = std::make_shared<store::ZoneEventCsvStream>(store_, std::move(filter), after);
  HttpResponse r;
  r.content_type = "text/csv; charset=utf-8";
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"zone-events.csv\"");
  r.body = store::zone_events_csv_header();
  r.next_chunk = [stream](std::string& out) { return stream->next(out); };
  return r;
}

}  // namespace uwbfuse::server::api
