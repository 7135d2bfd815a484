#pragma once
// Small helpers shared by the REST handler files (internal to server/api).
#include <initializer_list>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/api/fix_params.h"
#include "server/api/rest_api.h"
#include "server/text/utf8.h"

namespace uwbfuse::server::api {

inline HttpResponse json_response(const nlohmann::json& body, unsigned status = 200) {
  HttpResponse r;
  r.status = status;
  r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return r;
}

// {"anchors": [{"id","x","y","z"}, ...]} (metres), the body of GET /api/v1/anchors.
inline nlohmann::json anchors_json(const std::vector<drivers::AnchorPosition>& anchors) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& a : anchors) arr.push_back({{"id", a.id}, {"x", a.p.x()}, {"y", a.p.y()}, {"z", a.p.z()}});
  return {{"anchors", arr}};
}

inline HttpResponse bad_parameter(const ParamError& e) {
  return error_response(400, "bad_parameter", e.message + " (parameter: " + e.parameter + ")");
}

inline HttpResponse bad_body(const std::string& message) { return error_response(400, "bad_body", message); }

// The body as JSON of any type (discarded when it is none), and the first key given twice in one
// object, or "" (a JSON parser would keep one of the two silently).
inline std::string parse_json_body(const HttpRequest& req, nlohmann::json& out) {
  using json = nlohmann::json;
  std::vector<std::set<std::string>> keys;  // per open object
  std::string duplicate;
  const json::parser_callback_t cb = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second &&
        duplicate.empty())
      duplicate = parsed.get<std::string>();
    return true;
  };
  out = json::parse(req.body, cb, false);
  return duplicate;
}

inline HttpResponse duplicate_key(const std::string& key) { return bad_body(key + ": given twice; give each field once"); }

// The body as a JSON object, or the error to answer (a key given twice in one object is one).
inline std::optional<HttpResponse> parse_object(const HttpRequest& req, const char* example, nlohmann::json& out) {
  const std::string duplicate = parse_json_body(req, out);
  if (out.is_discarded() || !out.is_object())
    return bad_body(std::string("the body must be a JSON object like ") + example);
  if (!duplicate.empty()) return duplicate_key(duplicate);
  return std::nullopt;
}

// An error naming the first field of `body` (an object) not in `known`, and the accepted ones.
inline std::optional<HttpResponse> unknown_fields(const nlohmann::json& body, std::initializer_list<const char*> known,
                                                  const std::string& where = "") {
  for (const auto& [k, v] : body.items()) {
    bool ok = false;
    for (const char* n : known) ok = ok || k == n;
    if (ok) continue;
    std::string list;
    for (const char* n : known) list += (list.empty() ? "" : ", ") + std::string(n);
    return bad_body(where + k + ": unknown field (accepted: " + list + ")");
  }
  return std::nullopt;
}

// A required string field of 1..max printable characters (no control characters); `where`
// prefixes the field's name in the message ("zones[2].").
inline std::optional<HttpResponse> text_field(const nlohmann::json& body, const char* field, std::size_t max,
                                              std::string& out, const std::string& where = "") {
  const std::string name = where + field;
  if (!body.contains(field) || !body[field].is_string())
    return bad_body(name + ": expected a string of 1.." + std::to_string(max) + " characters");
  out = body[field].get<std::string>();
  const std::size_t length = text::utf8_characters(out);
  if (out.empty() || length > max)
    return bad_body(name + ": expected 1.." + std::to_string(max) + " characters, got " + std::to_string(length));
  for (unsigned char c : out)
    if (c < 0x20 || c == 0x7f) return bad_body(name + ": must not contain control characters");
  return std::nullopt;
}

}  // namespace uwbfuse::server::api
