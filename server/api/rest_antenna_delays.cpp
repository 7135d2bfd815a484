// REST handlers for the antenna delays (GET/PUT /api/v1/antenna-delays) and the live tag-delay
// calibration (/api/v1/calibration/tag-delay). The pipeline side is AntennaDelayControl; here:
// parameters, bodies and their errors. Mutations need `admin` (the dispatcher checks).
#include <cmath>

#include "server/api/rest_api.h"
#include "server/api/rest_util.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;
constexpr double kMaxCoordinate = 1e4;  // metres, as for anchors
constexpr double kMinDuration = 1.0, kMaxDuration = 600.0, kDefaultDuration = 10.0;  // s

HttpResponse no_control() {
  return error_response(503, "unavailable", "antenna delays are not available in this server (serve runs them)");
}

HttpResponse answer(ControlAnswer a) {
  if (auto* body = std::get_if<json>(&a)) return json_response(*body);
  const auto& e = std::get<ControlError>(a);
  return error_response(e.status, e.code, e.message);
}

}  // namespace

HttpResponse RestApi::get_antenna_delays(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!delays_) return no_control();
  return json_response(delays_->delays());
}

HttpResponse RestApi::put_antenna_delays(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!delays_) return no_control();
  json body;
  if (auto e = parse_object(req, R"({"anchors":{"A0":{"delta_m":0.031,"sigma_m":0.004}},"tags":{"T0":{"ticks":64}}})", body))
    return std::move(*e);
  return answer(delays_->put_delays(body));
}

HttpResponse RestApi::get_tag_delay(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!delays_) return no_control();
  return json_response(delays_->tag_delay());
}

HttpResponse RestApi::start_tag_delay(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!delays_) return no_control();
  json body;
  if (auto e = parse_object(req, R"({"tag":"T0","point":1,"duration_s":10})", body)) return std::move(*e);
  if (auto e = unknown_fields(body, {"tag", "point", "duration_s"})) return std::move(*e);
  if (!body.contains("tag") || !body["tag"].is_string() || body["tag"].get<std::string>().empty())
    return bad_body("tag: expected the tag's id, e.g. \"T0\"");
  const std::string tag = body["tag"].get<std::string>();
  double duration = kDefaultDuration;
  if (body.contains("duration_s")) {
    const json& d = body["duration_s"];
    if (!d.is_number() || !std::isfinite(d.get<double>()) || d.get<double>() < kMinDuration || d.get<double>() > kMaxDuration)
      return bad_body("duration_s: expected a number of seconds from 1 to 600 (10 is plenty at 10 Hz)");
    duration = d.get<double>();
  }
  if (!body.contains("point")) return bad_body("point: required: a reference point id, or {\"x\",\"y\",\"z\"} in m");
  const json& p = body["point"];
  fusion::Vec3 point;
  std::string name;
  if (p.is_number_integer() || p.is_number_unsigned()) {
    const auto rp = store_.reference_point(p.get<std::int64_t>());
    if (!rp) return bad_body("point: no reference point " + p.dump() + "; see GET /api/v1/reference-points");
    point = rp->point.p;
    name = rp->point.name;
  } else if (p.is_object()) {
    if (auto e = unknown_fields(p, {"x", "y", "z"}, "point.")) return std::move(*e);
    for (int k = 0; k < 3; ++k) {
      const char* axis = k == 0 ? "x" : k == 1 ? "y" : "z";
      if (!p.contains(axis) || !p[axis].is_number() || !std::isfinite(p[axis].get<double>()) ||
          std::abs(p[axis].get<double>()) > kMaxCoordinate)
        return bad_body(std::string("point.") + axis + ": expected a number within +/-10000 m");
      point[k] = p[axis].get<double>();
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f) m", point.x(), point.y(), point.z());
    name = buf;
  } else {
    return bad_body("point: expected a reference point id (a whole number) or {\"x\",\"y\",\"z\"} in m");
  }
  if (auto e = delays_->start_tag_delay(tag, point, name, duration)) return error_response(e->status, e->code, e->message);
  return json_response(delays_->tag_delay(), 202);
}

HttpResponse RestApi::apply_tag_delay(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!delays_) return no_control();
  return answer(delays_->apply_tag_delay());
}

}  // namespace uwbfuse::server::api
