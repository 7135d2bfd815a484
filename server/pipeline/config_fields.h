#pragma once
// Reading one object of the configuration file (docs/configuration.md): unknown keys are errors,
// and every error names the field (`site.json:.sources[0].baud: unknown field (accepted here: ...)`)
// and says what is accepted. Shared by live_config.cpp, storage_config.cpp and http_config.cpp.
#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "server/pipeline/live_config.h"

namespace uwbfuse::pipeline::config_fields {

using nlohmann::json;

[[noreturn]] inline void fail(const std::string& field, const std::string& why) { throw ConfigError(field + ": " + why); }

inline std::string type_name(const json& v) { return v.type_name(); }

// An object whose keys must all be known; each get_* names the field in its error.
class Fields {
 public:
  Fields(const json& obj, std::string path, std::set<std::string> known) : obj_(obj), path_(std::move(path)) {
    if (!obj_.is_object()) fail(path_, "expected an object, got " + type_name(obj_));
    for (const auto& [key, value] : obj_.items()) {
      if (!known.count(key)) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        fail(field(key), "unknown field (accepted here: " + list + ")");
      }
    }
  }
  std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool has(const std::string& key) const { return obj_.contains(key); }
  const json& at(const std::string& key) const { return obj_.at(key); }

  double number(const std::string& key, double fallback, double min, double max, bool required = false) const {
    if (!has(key)) {
      if (required) fail(field(key), "required (a number from " + num(min) + " to " + num(max) + ")");
      return fallback;
    }
    const json& v = at(key);
    if (!v.is_number()) fail(field(key), "expected a number, got " + type_name(v));
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < min || d > max)
      fail(field(key), "must be from " + num(min) + " to " + num(max) + ", got " + v.dump());
    return d;
  }
  long integer(const std::string& key, long fallback, long min, long max) const {
    if (!has(key)) return fallback;
    const json& v = at(key);
    if (!v.is_number_integer() && !v.is_number_unsigned())
      fail(field(key), "expected a whole number, got " + v.dump());
    const long n = v.get<long>();
    if (n < min || n > max) fail(field(key), "must be from " + std::to_string(min) + " to " + std::to_string(max) + ", got " + v.dump());
    return n;
  }
  std::string text(const std::string& key, const std::string& fallback, bool required = false) const {
    if (!has(key)) {
      if (required) fail(field(key), "required (a string)");
      return fallback;
    }
    const json& v = at(key);
    if (!v.is_string()) fail(field(key), "expected a string, got " + type_name(v));
    return v.get<std::string>();
  }
  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    const json& v = at(key);
    if (!v.is_boolean()) fail(field(key), "expected true or false, got " + v.dump());
    return v.get<bool>();
  }
  const json& array(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_array()) fail(field(key), "expected an array, got " + type_name(v));
    return v;
  }

 private:
  static std::string num(double d) {
    std::ostringstream s;
    s << d;
    return s.str();
  }
  const json& obj_;
  std::string path_;
};

}  // namespace uwbfuse::pipeline::config_fields
