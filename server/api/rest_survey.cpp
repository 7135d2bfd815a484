// REST handlers of the live anchor survey (docs/api.md "Survey"; docs/commissioning.md "Live
// survey") and of the anchor layout versions it and every other replacement keep.
#include <cmath>

#include "server/api/rest_api.h"
#include "server/api/rest_util.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;
constexpr double kMinDuration = 1, kMaxDuration = 3600, kDefaultDuration = 60;  // s
constexpr double kMaxHeight = 1000;  // m, as `uwbfuse survey --height`
constexpr std::size_t kMaxHeights = 32;  // one per anchor, as many as PUT /api/v1/anchors takes

HttpResponse no_survey() {
  return error_response(503, "unavailable", "this server runs no pipeline to survey with (see docs/commissioning.md)");
}

json version_json(const store::AnchorVersion& v) {
  json j = anchors_json(v.anchors);
  j["id"] = v.id;
  j["ts"] = v.ts;
  j["reason"] = v.reason;
  return j;
}

}  // namespace

HttpResponse RestApi::replace_anchors(const std::vector<drivers::AnchorPosition>& anchors, const std::string& reason) {
  const std::optional<std::int64_t> kept = store_.put_anchors(anchors, reason);
  if (anchors_listener_) anchors_listener_(anchors);
  json body = anchors_json(store_.anchors());
  body["kept_version"] = kept ? json(*kept) : json(nullptr);
  return json_response(body);
}

HttpResponse RestApi::list_anchor_versions(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json arr = json::array();
  for (const auto& v : store_.anchor_versions()) arr.push_back(version_json(v));
  return json_response({{"versions", arr}, {"max_versions", store::kMaxAnchorVersions}});
}

HttpResponse RestApi::restore_anchor_version(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  const auto v = store_.anchor_version(id);
  if (!v)
    return error_response(404, "not_found", "no anchor version " + std::to_string(id) +
                                                " (the newest " + std::to_string(store::kMaxAnchorVersions) +
                                                " are kept); see GET /api/v1/anchors/versions");
  if (v->anchors.empty()) return error_response(409, "conflict", "anchor version " + std::to_string(id) + " holds no anchors");
  return replace_anchors(v->anchors, "restore of version " + std::to_string(id));
}

HttpResponse RestApi::get_survey(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!survey_) return no_survey();
  return json_response(survey_->status());
}

HttpResponse RestApi::start_survey(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!survey_) return no_survey();
  json body = json::object();
  if (req.body.find_first_not_of(" \t\r\n") != std::string::npos)
    if (auto e = parse_object(req, R"({"duration_s":60,"heights":{"A0":2.45},"bias":true})", body)) return std::move(*e);
  if (auto e = unknown_fields(body, {"duration_s", "heights", "bias"})) return std::move(*e);
  SurveyRequest request;
  request.duration_s = kDefaultDuration;
  if (body.contains("duration_s")) {
    const json& d = body["duration_s"];
    if (!d.is_number() || !std::isfinite(d.get<double>()) || d.get<double>() < kMinDuration ||
        d.get<double>() > kMaxDuration)
      return bad_body("duration_s: expected seconds from 1 to 3600 (the time to collect anchor ranges), got " + d.dump());
    request.duration_s = d.get<double>();
  }
  if (body.contains("heights")) {
    const json& h = body["heights"];
    if (!h.is_object()) return bad_body(R"(heights: expected an object of anchor id -> height in m, like {"A0":2.45})");
    if (h.size() > kMaxHeights) return bad_body("heights: at most " + std::to_string(kMaxHeights) + " anchors");
    for (const auto& [id, z] : h.items()) {
      if (id.empty() || id.size() > 16) return bad_body("heights: an anchor id must have 1..16 characters, got \"" + id + "\"");
      if (!z.is_number() || !std::isfinite(z.get<double>()) || std::abs(z.get<double>()) > kMaxHeight)
        return bad_body("heights." + id + ": expected a height in m from -1000 to 1000, got " + z.dump());
      request.heights[id] = z.get<double>();
    }
  }
  if (body.contains("bias")) {
    if (!body["bias"].is_boolean())
      return bad_body("bias: expected true (estimate the anchors' common range bias) or false, got " + body["bias"].dump());
    request.bias = body["bias"].get<bool>();
  }
  request.configured = store_.anchors();
  if (!survey_->start(std::move(request)))
    return error_response(409, "conflict",
                          "a survey is already running (GET /api/v1/survey shows its progress); wait for it or cancel "
                          "it with DELETE /api/v1/survey");
  return json_response(survey_->status(), 202);
}

HttpResponse RestApi::cancel_survey(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!survey_) return no_survey();
  if (!survey_->cancel()) return error_response(409, "conflict", "no survey is running; nothing to cancel");
  return json_response(survey_->status());
}

HttpResponse RestApi::apply_survey(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!survey_) return no_survey();
  const SurveyApply a = survey_->take_apply(store_.anchors());
  if (!a.refused.empty()) return error_response(409, "conflict", a.refused);
  return replace_anchors(a.anchors, "survey apply");
}

}  // namespace uwbfuse::server::api
