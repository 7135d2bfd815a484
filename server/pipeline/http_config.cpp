#include "server/pipeline/http_config.h"

#include <set>

#include <nlohmann/json.hpp>

#include "server/pipeline/config_fields.h"

namespace uwbfuse::pipeline {
namespace {

using config_fields::fail;
using config_fields::Fields;
using nlohmann::json;

template <std::size_t N>
std::optional<std::string> one_of(const Fields& f, const std::string& key, const char* const (&accepted)[N]) {
  if (!f.has(key)) return std::nullopt;
  const std::string v = f.text(key, "");
  std::string list;
  for (const char* a : accepted) {
    if (v == a) return v;
    list += (list.empty() ? "" : ", ") + std::string(a);
  }
  fail(f.field(key), "one of " + list + "; got \"" + v + "\"");
}

}  // namespace

std::optional<std::uint64_t> HttpConfig::uint(const UintSetting& s) const {
  for (const auto& [field, value] : uints)
    if (field == s.field) return value;
  return std::nullopt;
}

HttpConfig parse_http_config(const json& doc, const std::string& field) {
  namespace hs = http_settings;
  std::set<std::string> known = {"rate_limit", "rate_burst", "allow_origin", "require_read_token", "log_level", "log_format",
                                 "tls_cert", "tls_key"};
  for (const auto& s : hs::kUint) known.insert(s.field);
  const Fields f(doc, field, known);
  HttpConfig c;
  for (const auto& s : hs::kUint)
    if (f.has(s.field))
      c.uints.emplace_back(s.field, static_cast<std::uint64_t>(f.integer(s.field, 0, static_cast<long>(s.min),
                                                                         static_cast<long>(s.max))));
  if (f.has("rate_limit")) c.rate_limit = f.number("rate_limit", 0, 0, hs::kMaxRateLimit);
  if (f.has("rate_burst")) c.rate_burst = f.number("rate_burst", 0, hs::kMinRateBurst, hs::kMaxRateBurst);
  if (f.has("allow_origin")) {
    const json& list = f.array("allow_origin");
    c.allow_origin.emplace();
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_string() || list[i].get<std::string>().empty())
        fail(f.field("allow_origin") + "[" + std::to_string(i) + "]",
             "expected an origin such as \"https://dash.example.com\" (or \"*\"), got " + list[i].dump());
      c.allow_origin->push_back(list[i].get<std::string>());
    }
  }
  if (f.has("require_read_token")) {
    const json& v = f.at("require_read_token");
    if (!v.is_boolean()) fail(f.field("require_read_token"), "expected true or false, got " + v.dump());
    c.require_read_token = v.get<bool>();
  }
  c.log_level = one_of(f, "log_level", hs::kLogLevels);
  c.log_format = one_of(f, "log_format", hs::kLogFormats);
  for (const auto& [key, value] : {std::pair{"tls_cert", &c.tls_cert}, std::pair{"tls_key", &c.tls_key}}) {
    if (!f.has(key)) continue;
    *value = f.text(key, "");
    if ((*value)->empty()) fail(f.field(key), "expected a file name (PEM)");
  }
  return c;
}

json to_json(const HttpConfig& c) {
  json doc = json::object();
  for (const auto& [field, value] : c.uints) doc[field] = value;
  if (c.rate_limit) doc["rate_limit"] = *c.rate_limit;
  if (c.rate_burst) doc["rate_burst"] = *c.rate_burst;
  if (c.allow_origin) doc["allow_origin"] = *c.allow_origin;
  if (c.require_read_token) doc["require_read_token"] = *c.require_read_token;
  if (c.log_level) doc["log_level"] = *c.log_level;
  if (c.log_format) doc["log_format"] = *c.log_format;
  if (c.tls_cert) doc["tls_cert"] = *c.tls_cert;
  if (c.tls_key) doc["tls_key"] = *c.tls_key;
  return doc;
}

}  // namespace uwbfuse::pipeline
