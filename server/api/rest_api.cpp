#include "server/api/rest_api.h"

#include <cmath>
#include <map>
#include <set>

#include "server/api/fix_params.h"
#include "server/api/rest_util.h"
#include "server/api/storage_health.h"
#include "server/obs/health_json.h"
#include "server/store/fix_csv_cursor.h"
#include "server/api/fix_json.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;
constexpr std::string_view kPrefix = "/api/v1/";
constexpr std::size_t kMaxAnchors = 32;
constexpr double kMaxCoordinate = 1e4;  // metres; a coordinate beyond 10 km is a typo, not a room

json stat_json(const fusion::stats::ErrorSummary& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"max", s.max}, {"rmse", s.rmse},
          {"std", s.std}, {"cep50", s.cep50}, {"cep95", s.cep95}};
}

// Splits "runs/7/stop" against "runs/{id}/stop"; on a match `id` gets the {id} segment.
bool match_pattern(std::string_view pattern, std::string_view path, std::string_view& id) {
  for (;;) {
    const auto ps = pattern.find('/'), qs = path.find('/');
    const std::string_view pseg = pattern.substr(0, ps), qseg = path.substr(0, qs);
    if (pseg == "{id}") {
      if (qseg.empty()) return false;
      id = qseg;
    } else if (pseg != qseg) {
      return false;
    }
    if (ps == std::string_view::npos || qs == std::string_view::npos) return ps == qs;
    pattern.remove_prefix(ps + 1);
    path.remove_prefix(qs + 1);
  }
}

HttpResponse auth_error(unsigned status, const std::string& code, const std::string& message,
                        const std::string& challenge) {
  HttpResponse r = error_response(status, code, message);
  r.headers.emplace_back("WWW-Authenticate", challenge);
  return r;
}

}  // namespace

HttpResponse error_response(unsigned status, const std::string& code, const std::string& message) {
  return json_response({{"error", {{"code", code}, {"message", message}}}}, status);
}

struct RestApi::Route {
  std::string_view pattern;  // below /api/v1/; "{id}" is a positive integer path segment
  std::string_view method;
  Handler handler;
};

const std::vector<RestApi::Route>& RestApi::route_table() {
  static const std::vector<Route> kRoutes = {
      {"health", "GET", &RestApi::health},
      {"tracking", "GET", &RestApi::tracking},
      {"anchors", "GET", &RestApi::get_anchors},
      {"anchors", "PUT", &RestApi::put_anchors},
      {"anchors/versions", "GET", &RestApi::list_anchor_versions},
      {"anchors/versions/{id}/restore", "POST", &RestApi::restore_anchor_version},
      {"survey", "GET", &RestApi::get_survey},
      {"survey", "POST", &RestApi::start_survey},
      {"survey", "DELETE", &RestApi::cancel_survey},
      {"survey/apply", "POST", &RestApi::apply_survey},
      {"reference-points", "GET", &RestApi::list_reference_points},
      {"reference-points", "POST", &RestApi::create_reference_point},
      {"reference-points/{id}", "GET", &RestApi::get_reference_point},
      {"reference-points/{id}", "PUT", &RestApi::put_reference_point},
      {"reference-points/{id}", "DELETE", &RestApi::delete_reference_point},
      {"tags", "GET", &RestApi::tags},
      {"fixes", "GET", &RestApi::fixes},
      {"fixes.csv", "GET", &RestApi::fixes_csv},
      {"stats", "GET", &RestApi::stats},
      {"runs", "GET", &RestApi::runs},
      {"runs", "POST", &RestApi::start_run},
      {"runs/{id}", "GET", &RestApi::get_run},
      {"runs/{id}/stop", "POST", &RestApi::stop_run},
      {"runs/{id}/arrivals", "GET", &RestApi::list_arrivals},
      {"runs/{id}/arrivals", "POST", &RestApi::add_arrival},
      {"antenna-delays", "GET", &RestApi::get_antenna_delays},
      {"antenna-delays", "PUT", &RestApi::put_antenna_delays},
      {"calibration/tag-delay", "GET", &RestApi::get_tag_delay},
      {"calibration/tag-delay", "POST", &RestApi::start_tag_delay},
      {"calibration/tag-delay/apply", "POST", &RestApi::apply_tag_delay},
      {"imu/calibration", "POST", &RestApi::start_imu_calibration},
      {"imu/allan", "POST", &RestApi::start_imu_allan},
      {"imu/jobs/{id}", "GET", &RestApi::get_imu_job},
      {"zones", "GET", &RestApi::get_zones},
      {"zones", "PUT", &RestApi::put_zones},
      {"zone-events", "GET", &RestApi::zone_events},
      {"zone-events.csv", "GET", &RestApi::zone_events_csv},
      {"floorplan", "GET", &RestApi::get_floorplan},
      {"floorplan", "PUT", &RestApi::put_floorplan},
      {"floorplan/placement", "GET", &RestApi::get_floorplan_placement},
      {"floorplan/placement", "PUT", &RestApi::put_floorplan_placement},
      {"openapi.json", "GET", &RestApi::openapi},
      {"metrics", "GET", &RestApi::metrics},
  };
  return kRoutes;
}

std::vector<RouteInfo> RestApi::routes() {
  std::vector<RouteInfo> out;
  for (const auto& r : route_table()) {
    out.push_back({std::string(r.method), std::string(kPrefix) + std::string(r.pattern)});
    // Prometheus scrapes /metrics by convention; the same handler answers both paths.
    if (r.pattern == "metrics") out.push_back({std::string(r.method), "/metrics"});
  }
  return out;
}

RestApi::RestApi(store::Store& store, std::function<nlohmann::json()> health_provider, RestApiOptions options)
    : store_(store), health_provider_(std::move(health_provider)), opt_(options), auth_(store) {
  register_metrics();  // rest_metrics.cpp
}

HttpResponse RestApi::handle(const HttpRequest& req) {
  HttpResponse r;
  try {
    r = dispatch(req);
  } catch (const store::StoreUnavailable& e) {
    r = error_response(503, "unavailable", e.what());
  } catch (const std::exception& e) {
    r = error_response(500, "internal", std::string("internal error: ") + e.what());
  }
  const unsigned cls = r.status / 100;
  responses_[cls >= 1 && cls <= 5 ? cls : 5].inc();
  if (r.status == 401) unauthorized_.inc();
  if (r.status == 403) forbidden_.inc();
  return r;
}

HttpResponse RestApi::dispatch(const HttpRequest& req) {
  std::string_view rest;
  bool api_path = false;
  if (req.path == "/metrics") {
    rest = "metrics";
    api_path = true;
  } else if (req.path.size() > kPrefix.size() && req.path.compare(0, kPrefix.size(), kPrefix) == 0) {
    rest = std::string_view(req.path).substr(kPrefix.size());
    api_path = true;
  }
  const std::string method = req.method == "HEAD" ? "GET" : req.method;  // the network layer drops HEAD bodies
  const Route* route = nullptr;
  std::string allow;
  std::string_view id_text;
  if (api_path) {
    for (const auto& r : route_table()) {
      std::string_view id;
      if (!match_pattern(r.pattern, rest, id)) continue;
      id_text = id;
      if (!allow.empty()) allow += ", ";
      allow += r.method == "GET" ? "GET, HEAD" : std::string(r.method);
      if (r.method == method) route = &r;
    }
  }
  if (allow.empty()) return error_response(404, "not_found", "no API endpoint " + req.path + "; see docs/api.md");
  if (!route) {
    HttpResponse r = error_response(405, "method_not_allowed",
                                    req.method + " is not allowed on " + req.path + "; allowed: " + allow);
    r.headers.emplace_back("Allow", allow);
    return r;
  }
  const std::optional<Role> needed =
      method != "GET" ? std::optional<Role>(Role::admin)
                      : (opt_.require_read_token ? std::optional<Role>(Role::read) : std::nullopt);
  if (auto refused = authorize(req, needed)) return std::move(*refused);

  std::int64_t id = 0;
  if (!id_text.empty()) {
    const auto v = parse_positive_id(id_text);
    if (!v)
      return bad_parameter({"id", "the id in the path must be a positive integer, got '" + std::string(id_text) + "'"});
    id = *v;
  }
  // `token` is authentication, not a selection: handlers validate their parameters without it.
  if (!req.param("token")) return (this->*route->handler)(req, id);
  HttpRequest stripped = req;
  std::erase_if(stripped.query, [](const auto& kv) { return kv.first == "token"; });
  return (this->*route->handler)(stripped, id);
}

StreamGrant RestApi::authorize_stream(const HttpRequest& req) {
  StreamGrant grant;
  grant.refused = authorize(req, opt_.require_read_token ? std::optional<Role>(Role::read) : std::nullopt, &grant.token_id);
  return grant;
}

std::optional<HttpResponse> RestApi::authorize(const HttpRequest& req, std::optional<Role> needed,
                                               std::int64_t* token_id) {
  static const std::string kChallenge = "Bearer realm=\"uwbfuse\"";
  std::optional<std::string_view> token;
  int query_tokens = 0;
  for (const auto& [k, v] : req.query)
    if (k == "token") {
      ++query_tokens;
      token = v;
    }
  if (query_tokens > 1) return bad_parameter({"token", "parameter 'token' given more than once"});
  if (!req.authorization.empty()) {
    token = bearer_token(req.authorization);
    if (!token)
      return auth_error(401, "unauthorized", "the Authorization header must be 'Bearer <token>' (see docs/security.md)",
                        kChallenge + ", error=\"invalid_request\"");
  }
  if (!token) {
    if (!needed) return std::nullopt;
    return auth_error(401, "unauthorized",
                      std::string(req.method) + " " + req.path + " needs a token with role " + to_string(*needed) +
                          ": send 'Authorization: Bearer <token>' (create one with `uwbfuse token create`; "
                          "see docs/security.md)",
                      kChallenge);
  }
  // A token that is sent is always checked, even where none is needed: a client with a stale
  // token should learn so before it tries to write.
  const auto grant = auth_.authenticate_token(*token);
  const std::optional<Role> role = grant ? std::optional<Role>(grant->role) : std::nullopt;
  if (!role)
    return auth_error(401, "unauthorized", "the token is unknown or revoked (see `uwbfuse token list`)",
                      kChallenge + ", error=\"invalid_token\"");
  if (needed && !satisfies(*role, *needed))
    return auth_error(403, "forbidden",
                      std::string(req.method) + " " + req.path + " needs a token with role " + to_string(*needed) +
                          "; this token has role " + to_string(*role),
                      kChallenge + ", error=\"insufficient_scope\"");
  if (token_id) *token_id = grant->id;
  return std::nullopt;
}

HttpResponse RestApi::health(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json h = health_provider_ ? health_provider_() : json::object();
  if (!h.is_object()) h = json::object();
  if (!h.contains("status")) h["status"] = "ok";
  const auto c = store_.counters();
  json storage = h.contains("storage") && h["storage"].is_object() ? h["storage"] : json::object();
  storage.update(storage_health(store_, c));  // storage_health.cpp
  h["storage"] = storage;
  obs::put_health(h, registry_.snapshot());  // every layer's numbers, as /metrics has them
  if (storage_degrades_health(c)) {
    // The storage's alarm joins the process's reasons (or is the only one).
    const std::string why = storage_degraded_reason(c);
    json reasons = h.contains("reasons") && h["reasons"].is_array() ? h["reasons"] : json::array();
    reasons.push_back(why);
    h["status"] = "degraded";
    h["reasons"] = reasons;
    if (!h.contains("reason")) h["reason"] = why;
  }
  return json_response(h);
}

HttpResponse RestApi::tracking(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!tracking_provider_)
    return error_response(503, "unavailable", "this server runs no pipeline whose tags and anchors it could list");
  return json_response(tracking_provider_());
}

HttpResponse RestApi::get_anchors(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  return json_response(anchors_json(store_.anchors()));
}

HttpResponse RestApi::put_anchors(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json body;
  if (auto e = parse_object(req, R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0.3}, ...]})", body)) return std::move(*e);
  if (auto e = unknown_fields(body, {"anchors"})) return std::move(*e);
  if (!body.contains("anchors") || !body["anchors"].is_array())
    return bad_body("anchors: expected an array of {\"id\",\"x\",\"y\",\"z\"}");
  const json& arr = body["anchors"];
  if (arr.empty() || arr.size() > kMaxAnchors)
    return bad_body("anchors: expected 1.." + std::to_string(kMaxAnchors) + " anchors, got " +
                                               std::to_string(arr.size()));
  std::vector<drivers::AnchorPosition> anchors;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const json& a = arr[i];
    const std::string where = "anchors[" + std::to_string(i) + "]";
    if (!a.is_object()) return bad_body(where + ": expected an object");
    if (auto e = unknown_fields(a, {"id", "x", "y", "z"}, where + ".")) return std::move(*e);
    if (!a.contains("id") || !a["id"].is_string())
      return bad_body(where + ".id: expected a string like \"A0\"");
    const std::string id = a["id"].get<std::string>();
    if (id.empty() || id.size() > 16) return bad_body(where + ".id: expected 1..16 characters");
    for (unsigned char ch : id)
      if (ch < 0x21 || ch == 0x7f) return bad_body(where + ".id: no spaces or control characters");
    if (!ids.insert(id).second) return bad_body(where + ".id: duplicate id " + id);
    drivers::AnchorPosition pos;
    pos.id = id;
    for (int k = 0; k < 3; ++k) {
      const char* axis = k == 0 ? "x" : k == 1 ? "y" : "z";
      if (!a.contains(axis) || !a[axis].is_number())
        return bad_body(where + "." + axis + ": expected a number (metres)");
      const double v = a[axis].get<double>();
      if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate)
        return bad_body(where + "." + axis + ": expected a finite number within +/-10000 m");
      pos.p[k] = v;
    }
    anchors.push_back(pos);
  }
  return replace_anchors(anchors, "PUT /api/v1/anchors");
}

HttpResponse RestApi::tags(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json arr = json::array();
  std::map<std::string, json> by_tag;  // last_fixes() comes ordered by tag
  for (const auto& f : store_.last_fixes()) {
    json& entry = by_tag[f.fix.tag];
    if (entry.is_null()) entry = {{"tag", f.fix.tag}, {"last", json::object()}};
    entry["last"][fusion::to_string(f.fix.source)] = fix_to_json(f.fix, f.id);
  }
  for (auto& [tag, entry] : by_tag) arr.push_back(std::move(entry));
  return json_response({{"tags", arr}});
}

HttpResponse RestApi::fixes(const HttpRequest& req, std::int64_t) {
  FixParams p;
  if (auto e = parse_fix_params(req, true, p)) return bad_parameter(*e);
  const auto page = store_.fixes_page(p.filter, p.after, p.limit);
  // Built in place: an initializer list would deep-copy the 1,000 fix objects (a third of the page time).
  json body = json::object();
  json& arr = body["fixes"] = json::array();
  arr.get_ref<json::array_t&>().reserve(page.fixes.size());
  for (const auto& f : page.fixes) arr.push_back(fix_to_json(f.fix, f.id));
  body["next_cursor"] = page.next ? json(encode_cursor(*page.next)) : json(nullptr);
  return json_response(body);
}

HttpResponse RestApi::fixes_csv(const HttpRequest& req, std::int64_t) {
  FixParams p;
  if (auto e = parse_fix_params(req, false, p)) return bad_parameter(*e);
  std::shared_ptr<store::FixCsvExport> cursor = store_.open_fixes_csv(p.filter, p.after);
  if (!cursor) {
    HttpResponse r = error_response(503, "busy", "too many CSV exports running at once; retry shortly");
    r.headers.emplace_back("Retry-After", "5");
    return r;
  }
  HttpResponse r;
  r.content_type = "text/csv; charset=utf-8";
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"fixes.csv\"");
  r.body = store::FixCsvCursor::header();
  r.next_chunk = [cursor](std::string& out) { return cursor->next(out); };
  return r;
}

HttpResponse RestApi::stats(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {"run"})) return bad_parameter(*e);
  std::optional<std::int64_t> run;
  if (const auto* v = req.param("run")) {
    run = parse_positive_id(*v);
    if (!run) return bad_parameter({"run", "run must be a positive integer run id, got '" + *v + "'"});
    if (!store_.run(*run)) return error_response(404, "not_found", "no run " + *v + "; see /api/v1/runs");
  } else {
    run = current_run();
  }
  json out = {{"run", run ? json(*run) : json(nullptr)}, {"overall", json::object()}, {"points", json::array()}};
  if (!run) return json_response(out);

  std::map<std::int64_t, json> points;  // ref_point -> entry
  std::vector<std::int64_t> order;
  for (const auto& rp : store_.reference_points()) {
    points[rp.id] = {{"ref_point", rp.id}, {"name", rp.point.name}, {"x", rp.point.p.x()}, {"y", rp.point.p.y()}};
    order.push_back(rp.id);
  }
  for (const auto& s : store_.stats(*run)) {
    const char* src = fusion::to_string(s.source);
    if (s.ref_point == 0) {
      out["overall"][src] = stat_json(s.summary);
      continue;
    }
    auto it = points.find(s.ref_point);
    if (it == points.end()) {  // stats of a point since replaced: still reported, without a name
      it = points.emplace(s.ref_point, json{{"ref_point", s.ref_point}, {"name", nullptr}, {"x", nullptr}, {"y", nullptr}}).first;
      order.push_back(s.ref_point);
    }
    it->second[src] = stat_json(s.summary);
  }
  for (auto id : order) out["points"].push_back(points[id]);
  return json_response(out);
}

}  // namespace uwbfuse::server::api
