// REST handlers for reference points (CRUD), runs (list, start, stop) and arrivals of a tag at a
// reference point. Bodies are JSON objects; a bad one is a 400 `bad_body` naming the field and
// changes nothing.
#include <chrono>
#include <cmath>

#include "server/api/rest_api.h"
#include "server/api/rest_util.h"
#include "server/os/wall_clock.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;
constexpr double kMaxCoordinate = 1e4;     // metres, as for anchors
constexpr std::size_t kMaxNameLength = 64;
constexpr std::size_t kMaxRunNameLength = 200;
constexpr std::size_t kMaxConfigBytes = 64 * 1024;
constexpr std::size_t kMaxReferencePoints = 1000;
constexpr double kMaxRunTime = 1e9;        // seconds on the run's clock (~31 years)

json point_json(const store::StoredReferencePoint& r) {
  return {{"id", r.id}, {"name", r.point.name}, {"x", r.point.p.x()}, {"y", r.point.p.y()}, {"z", r.point.p.z()}};
}

json run_json(const store::RunInfo& r) {
  json j = {{"id", r.id}, {"name", r.name}, {"started_ts", r.started_ts},
            {"stopped_ts", r.stopped_ts ? json(*r.stopped_ts) : json(nullptr)}};
  json cfg = json::parse(r.config, nullptr, false);
  j["config"] = cfg.is_discarded() ? json(r.config) : cfg;
  return j;
}

json arrival_json(const store::ArrivalRecord& a) {
  return {{"id", a.id}, {"run", a.run}, {"tag", a.tag}, {"ref_point", a.ref_point},
          {"t", a.t ? json(*a.t) : json(nullptr)}, {"ts", a.ts}};
}

std::optional<HttpResponse> parse_point(const HttpRequest& req, store::ReferencePoint& out) {
  json body;
  if (auto e = parse_object(req, R"({"name":"P1","x":0.9,"y":0.9,"z":0.3})", body)) return e;
  if (auto e = unknown_fields(body, {"name", "x", "y", "z"})) return e;
  if (auto e = text_field(body, "name", kMaxNameLength, out.name)) return e;
  for (int k = 0; k < 3; ++k) {
    const char* axis = k == 0 ? "x" : k == 1 ? "y" : "z";
    if (!body.contains(axis) || !body[axis].is_number()) return bad_body(std::string(axis) + ": expected a number (metres)");
    const double v = body[axis].get<double>();
    if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate)
      return bad_body(std::string(axis) + ": expected a finite number within +/-10000 m");
    out.p[k] = v;
  }
  return std::nullopt;
}

HttpResponse no_point(std::int64_t id) {
  return error_response(404, "not_found", "no reference point " + std::to_string(id) + "; see /api/v1/reference-points");
}

HttpResponse no_run(std::int64_t id) {
  return error_response(404, "not_found", "no run " + std::to_string(id) + "; see /api/v1/runs");
}

HttpResponse no_content() {
  HttpResponse r;
  r.status = 204;
  r.content_type.clear();
  return r;
}

}  // namespace

void RestApi::notify_points() {
  if (points_listener_) points_listener_(store_.reference_points());
}

std::optional<std::int64_t> RestApi::current_run() {
  if (!runs_) return store_.latest_run();
  if (const std::int64_t id = runs_->current_run(); id != 0) return id;
  return std::nullopt;
}

namespace {

HttpResponse no_run_owner() {
  return error_response(503, "unavailable", "no run owner: runs are started and stopped by a running `uwbfuse serve`");
}

}  // namespace

// ---- reference points --------------------------------------------------------------------------

HttpResponse RestApi::list_reference_points(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json arr = json::array();
  for (const auto& r : store_.reference_points()) arr.push_back(point_json(r));
  return json_response({{"reference_points", arr}});
}

HttpResponse RestApi::create_reference_point(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  store::ReferencePoint p;
  if (auto e = parse_point(req, p)) return std::move(*e);
  if (store_.reference_points().size() >= kMaxReferencePoints)
    return error_response(409, "conflict", "at most " + std::to_string(kMaxReferencePoints) +
                                               " reference points; delete one first");
  const auto stored = store_.add_reference_point(p);
  notify_points();
  HttpResponse r = json_response(point_json(stored), 201);
  r.headers.emplace_back("Location", "/api/v1/reference-points/" + std::to_string(stored.id));
  return r;
}

HttpResponse RestApi::get_reference_point(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  const auto p = store_.reference_point(id);
  return p ? json_response(point_json(*p)) : no_point(id);
}

HttpResponse RestApi::put_reference_point(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  store::ReferencePoint p;
  if (auto e = parse_point(req, p)) return std::move(*e);
  if (!store_.update_reference_point(id, p)) return no_point(id);
  notify_points();
  return json_response(point_json({id, p}));
}

HttpResponse RestApi::delete_reference_point(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!store_.delete_reference_point(id)) return no_point(id);
  notify_points();
  return no_content();
}

// ---- runs --------------------------------------------------------------------------------------

HttpResponse RestApi::runs(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json arr = json::array();
  for (const auto& r : store_.runs()) arr.push_back(run_json(r));
  return json_response({{"runs", arr}});
}

HttpResponse RestApi::get_run(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  const auto r = store_.run(id);
  return r ? json_response(run_json(*r)) : no_run(id);
}

HttpResponse RestApi::start_run(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json body;
  if (auto e = parse_object(req, R"({"name":"walk 3","config":{}})", body)) return std::move(*e);
  if (auto e = unknown_fields(body, {"name", "config"})) return std::move(*e);
  std::string name;
  if (auto e = text_field(body, "name", kMaxRunNameLength, name)) return std::move(*e);
  std::string config = "{}";
  if (body.contains("config")) {
    if (!body["config"].is_object()) return bad_body("config: expected a JSON object");
    config = body["config"].dump();
    if (config.size() > kMaxConfigBytes) return bad_body("config: at most 64 KiB of JSON");
  }
  if (!runs_) return no_run_owner();
  // One run at a time: the run owner stops the current one where the new one starts.
  const store::RunInfo started = runs_->start_run(name, config);
  HttpResponse r = json_response(run_json(started), 201);
  r.headers.emplace_back("Location", "/api/v1/runs/" + std::to_string(started.id));
  return r;
}

HttpResponse RestApi::stop_run(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!req.body.empty()) {
    json body;
    if (parse_object(req, "{}", body) || !body.empty()) return bad_body("the body must be empty or {}");
  }
  if (!store_.run(id)) return no_run(id);
  if (!runs_) return no_run_owner();
  const auto stopped = runs_->stop_run(id);
  if (!stopped) return error_response(409, "conflict", "run " + std::to_string(id) + " is already stopped");
  return json_response(run_json(*stopped));
}

// ---- arrivals ----------------------------------------------------------------------------------

HttpResponse RestApi::list_arrivals(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!store_.run(id)) return no_run(id);
  json arr = json::array();
  for (const auto& a : store_.arrivals(id)) arr.push_back(arrival_json(a));
  return json_response({{"arrivals", arr}});
}

HttpResponse RestApi::add_arrival(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json body;
  if (auto e = parse_object(req, R"({"tag":"T0","ref_point":1,"t":12.5})", body)) return std::move(*e);
  if (auto e = unknown_fields(body, {"tag", "ref_point", "t"})) return std::move(*e);
  std::string tag;
  if (auto e = text_field(body, "tag", 64, tag)) return std::move(*e);
  if (!body.contains("ref_point") || !body["ref_point"].is_number_integer() || body["ref_point"].get<std::int64_t>() < 1)
    return bad_body("ref_point: expected a positive integer reference point id");
  const std::int64_t point = body["ref_point"].get<std::int64_t>();
  std::optional<double> t;
  if (body.contains("t") && !body["t"].is_null()) {
    if (!body["t"].is_number()) return bad_body("t: expected a number (seconds on the run's clock) or null");
    t = body["t"].get<double>();
    if (!std::isfinite(*t) || *t < 0 || *t > kMaxRunTime)
      return bad_body("t: expected a finite number of seconds in 0..1e9");
  }
  const auto run = store_.run(id);
  if (!run) return no_run(id);
  if (run->stopped_ts)
    return error_response(409, "conflict", "run " + std::to_string(id) + " is stopped; arrivals go to a running run");
  if (!store_.reference_point(point))
    return bad_body("ref_point: no reference point " + std::to_string(point) + "; see /api/v1/reference-points");
  const auto arrival = store_.add_arrival(id, tag, point, t, os::wall_clock_ms());
  if (runs_) runs_->arrival(arrival);
  return json_response(arrival_json(arrival), 201);
}

}  // namespace uwbfuse::server::api
