// REST handlers for the floor plan (GET/PUT /api/v1/floorplan, GET/PUT
// /api/v1/floorplan/placement): the image as its own bytes, checked against what it claims to be,
// and its placement in the anchors' frame as JSON. Mutations need `admin` (the dispatcher checks);
// the network layer lets this one route's body reach kFloorplanMaxBytes.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "server/api/image_sniff.h"
#include "server/api/rest_api.h"
#include "server/api/rest_util.h"
#include "server/api/crypto.h"
#include "server/os/wall_clock.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;
constexpr double kMaxCoordinate = 1e4;  // metres, as for anchors
constexpr double kMaxMetresPerPixel = 1e3;
constexpr double kMaxRotation = 360.0;  // degrees

std::string etag_of(const std::string& digest_hex) { return "\"" + digest_hex + "\""; }

// RFC 9110 13.1.2: `*`, or a comma-separated list of (possibly weak) entity tags; a GET compares
// weakly, so W/"x" matches "x".
bool none_match_hits(std::string_view header, const std::string& etag) {
  while (!header.empty()) {
    const auto comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    header = comma == std::string_view::npos ? std::string_view{} : header.substr(comma + 1);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item == "*") return true;
    if (item.substr(0, 2) == "W/") item.remove_prefix(2);
    if (item == etag) return true;
  }
  return false;
}

json placement_json(const store::FloorplanPlacement& p) {
  return {{"origin", {{"x", p.origin_x}, {"y", p.origin_y}}},
          {"metres_per_pixel", p.metres_per_pixel},
          {"rotation_deg", p.rotation_deg},
          {"updated_ts", p.updated_ts ? json(*p.updated_ts) : json(nullptr)}};
}

json image_json(const store::FloorplanInfo& img) {
  return {{"media_type", img.media_type}, {"bytes", img.bytes}, {"etag", etag_of(img.sha256)},
          {"updated_ts", img.updated_ts}};
}

// The placement, and what image it places (null: none stored), so a client learns whether to
// fetch an image without asking for one that is not there.
json placement_answer(store::Store& store) {
  json out = placement_json(store.floorplan_placement());
  const auto info = store.floorplan_info();
  out["image"] = info ? image_json(*info) : json(nullptr);
  return out;
}

// A finite number within [lo, hi] at body[key] (where: the field's path for the message).
std::optional<HttpResponse> number_field(const json& body, const char* key, const std::string& where, double lo,
                                         double hi, const char* unit, double& out) {
  if (!body.contains(key) || !body[key].is_number())
    return bad_body(where + key + ": expected a number (" + unit + ")");
  out = body[key].get<double>();
  if (!std::isfinite(out) || out < lo || out > hi) {
    char range[96];
    std::snprintf(range, sizeof range, "expected a finite number from %g to %g %s", lo, hi, unit);
    return bad_body(where + key + ": " + range);
  }
  return std::nullopt;
}

}  // namespace

HttpResponse RestApi::get_floorplan(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  const auto info = store_.floorplan_info();
  if (!info) return error_response(404, "not_found", "no floor plan stored; upload one with PUT /api/v1/floorplan");
  HttpResponse r;
  // Revalidate every time (an admin may replace the image at any moment), but a browser holding
  // the same bytes gets a bodiless 304 instead of megabytes.
  r.headers.emplace_back("ETag", etag_of(info->sha256));
  r.headers.emplace_back("Cache-Control", "no-cache");
  if (!req.if_none_match.empty() && none_match_hits(req.if_none_match, etag_of(info->sha256))) {
    r.status = 304;
    r.content_type.clear();
    return r;
  }
  auto img = store_.floorplan();
  if (!img) return error_response(404, "not_found", "no floor plan stored; upload one with PUT /api/v1/floorplan");
  r.headers[0].second = etag_of(img->sha256);  // replaced between the two reads: the bytes' own tag
  r.content_type = img->media_type;
  if (img->media_type == "image/svg+xml") {
    // An SVG is a document that can carry script and links. The dashboard draws it as an image
    // (where script never runs), but a user opening this URL directly would get it as a page of
    // this origin: the sandbox makes it a unique origin with script, forms and plugins off. The
    // network layer keeps its own policy beside this one; a browser enforces both.
    r.headers.emplace_back("Content-Security-Policy", "sandbox; default-src 'none'; style-src 'unsafe-inline'; img-src data:");
  }
  r.body = std::move(img->bytes);
  return r;
}

HttpResponse RestApi::put_floorplan(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  const std::string declared = media_type_of(req.content_type);
  if (declared != "image/png" && declared != "image/jpeg" && declared != "image/svg+xml")
    return error_response(415, "unsupported_media_type",
                          "Content-Type: expected image/png, image/jpeg or image/svg+xml, got '" +
                              (req.content_type.empty() ? std::string("(none)") : req.content_type.substr(0, 100)) + "'");
  if (req.body.size() > kFloorplanMaxBytes)  // the network layer refuses these first; kept for other callers
    return error_response(413, "payload_too_large",
                          "floor plan image exceeds " + std::to_string(kFloorplanMaxBytes) + " bytes (20 MiB)");
  if (req.body.empty()) return bad_body("body: expected the image's bytes (" + declared + "), got none");
  const SniffedImage found = sniff_image(req.body);
  if (found.media_type != declared)
    return error_response(415, "unsupported_media_type",
                          "Content-Type says " + declared + " but the body is " + found.found +
                              "; send image/png, image/jpeg or image/svg+xml with the matching type");
  store::FloorplanImage img;
  img.media_type = declared;
  img.sha256 = sha256_hex(req.body);
  img.updated_ts = os::wall_clock_ms();
  img.bytes = req.body;
  store_.put_floorplan(img);
  json out = image_json({img.media_type, static_cast<std::int64_t>(img.bytes.size()), img.sha256, img.updated_ts});
  out["placement"] = placement_json(store_.floorplan_placement());
  return json_response(out);
}

HttpResponse RestApi::get_floorplan_placement(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  return json_response(placement_answer(store_));
}

HttpResponse RestApi::put_floorplan_placement(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  json body;
  if (auto e = parse_object(req, R"({"origin":{"x":0,"y":0},"metres_per_pixel":0.01,"rotation_deg":0})", body))
    return std::move(*e);
  if (auto e = unknown_fields(body, {"origin", "metres_per_pixel", "rotation_deg"})) return std::move(*e);
  store::FloorplanPlacement p;
  if (!body.contains("origin") || !body["origin"].is_object())
    return bad_body("origin: expected {\"x\",\"y\"}, the image's top-left corner in m");
  const json& o = body["origin"];
  if (auto e = unknown_fields(o, {"x", "y"}, "origin.")) return std::move(*e);
  if (auto e = number_field(o, "x", "origin.", -kMaxCoordinate, kMaxCoordinate, "m", p.origin_x)) return std::move(*e);
  if (auto e = number_field(o, "y", "origin.", -kMaxCoordinate, kMaxCoordinate, "m", p.origin_y)) return std::move(*e);
  if (auto e = number_field(body, "metres_per_pixel", "", 0.0, kMaxMetresPerPixel, "m/px", p.metres_per_pixel))
    return std::move(*e);
  if (p.metres_per_pixel <= 0) return bad_body("metres_per_pixel: expected a number > 0 (m/px)");
  if (auto e = number_field(body, "rotation_deg", "", -kMaxRotation, kMaxRotation, "degrees", p.rotation_deg))
    return std::move(*e);
  p.updated_ts = os::wall_clock_ms();
  store_.put_floorplan_placement(p);
  return json_response(placement_answer(store_));
}

}  // namespace uwbfuse::server::api
