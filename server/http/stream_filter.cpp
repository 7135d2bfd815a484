#include "server/http/stream_filter.h"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace uwbfuse::server::http {
namespace {

// Tags are device names ("T0"); anything else is a mistake or an attack, not a tag.
bool valid_tag(std::string_view t) {
  if (t.empty() || t.size() > kMaxTagLength) return false;
  return std::all_of(t.begin(), t.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-' || c == '.' || c == ':';
  });
}

// "zone" selects the zone enter/exit events (docs/api.md, "Zones"), which are no fixes' source.
bool valid_source(std::string_view s) { return s == "uwb" || s == "fused" || s == kZoneEventSource; }

bool add_tag(StreamFilter& f, std::string_view t, const char* parameter, FilterError& error) {
  if (!valid_tag(t)) {
    error = {parameter, "tag '" + std::string(t.substr(0, kMaxTagLength)) + "' is not 1-" + std::to_string(kMaxTagLength) +
                            " characters of A-Z a-z 0-9 _ - . :"};
    return false;
  }
  if (f.tags.size() >= kMaxFilterTags) {
    error = {parameter, "at most " + std::to_string(kMaxFilterTags) + " tags per subscription"};
    return false;
  }
  if (std::find(f.tags.begin(), f.tags.end(), t) == f.tags.end()) f.tags.emplace_back(t);
  return true;
}

bool add_source(StreamFilter& f, std::string_view s, const char* parameter, FilterError& error) {
  if (!valid_source(s)) {
    error = {parameter, "source '" + std::string(s.substr(0, 16)) + "' is not one of uwb, fused, zone"};
    return false;
  }
  if (std::find(f.sources.begin(), f.sources.end(), s) == f.sources.end()) f.sources.emplace_back(s);
  return true;
}

template <class Add>
bool split_list(std::string_view list, const char* parameter, FilterError& error, Add add) {
  if (list.empty()) {
    error = {parameter, std::string("parameter '") + parameter + "' is empty; leave it out to get everything"};
    return false;
  }
  for (;;) {
    const auto comma = list.find(',');
    if (!add(list.substr(0, comma))) return false;
    if (comma == std::string_view::npos) return true;
    list.remove_prefix(comma + 1);
  }
}

}  // namespace

bool StreamFilter::matches(std::string_view tag, std::string_view source) const {
  if (!tags.empty() && std::find(tags.begin(), tags.end(), tag) == tags.end()) return false;
  return sources.empty() || std::find(sources.begin(), sources.end(), source) != sources.end();
}

std::string StreamFilter::to_json() const {
  return nlohmann::json{{"type", "subscribed"}, {"tags", tags}, {"sources", sources}}.dump();
}

std::optional<StreamFilter> filter_from_query(const std::vector<std::pair<std::string, std::string>>& query,
                                              FilterError& error) {
  StreamFilter f;
  bool seen_tags = false, seen_sources = false;
  for (const auto& [k, v] : query) {
    if (k == "token") continue;
    if (k == "batch") {
      if (v != "0" && v != "1") {
        error = {"batch", "parameter 'batch' must be 0 or 1"};
        return std::nullopt;
      }
      f.batch = v == "1";
      continue;
    }
    if (k == "tags" || k == "sources") {
      bool& seen = k == "tags" ? seen_tags : seen_sources;
      if (seen) {
        error = {k, "parameter '" + k + "' given more than once; list the values comma-separated"};
        return std::nullopt;
      }
      seen = true;
      const bool ok = k == "tags" ? split_list(v, "tags", error, [&](std::string_view t) { return add_tag(f, t, "tags", error); })
                                  : split_list(v, "sources", error, [&](std::string_view s) { return add_source(f, s, "sources", error); });
      if (!ok) return std::nullopt;
      continue;
    }
    error = {k.substr(0, 64), "unknown parameter '" + k.substr(0, 64) + "'; the stream takes tags, sources, batch and token"};
    return std::nullopt;
  }
  return f;
}

std::optional<StreamFilter> filter_from_message(std::string_view text, FilterError& error) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    error = {"message", "not a JSON object; send {\"type\":\"subscribe\",\"tags\":[...],\"sources\":[...]}"};
    return std::nullopt;
  }
  const auto type = j.find("type");
  if (type == j.end() || *type != "subscribe") {
    error = {"type", "unknown message type; the only one is \"subscribe\""};
    return std::nullopt;
  }
  StreamFilter f;
  for (const auto& [key, value] : j.items()) {
    if (key == "type") continue;
    if (key != "tags" && key != "sources") {
      error = {key.substr(0, 64), "unknown field '" + key.substr(0, 64) + "'; subscribe takes tags and sources"};
      return std::nullopt;
    }
    const char* name = key == "tags" ? "tags" : "sources";
    if (!value.is_array()) {
      error = {name, std::string("'") + name + "' must be an array of strings (empty = all)"};
      return std::nullopt;
    }
    for (const auto& item : value) {
      if (!item.is_string()) {
        error = {name, std::string("'") + name + "' must be an array of strings"};
        return std::nullopt;
      }
      const auto& s = item.get_ref<const std::string&>();
      if (!(key == "tags" ? add_tag(f, s, name, error) : add_source(f, s, name, error))) return std::nullopt;
    }
  }
  return f;
}

}  // namespace uwbfuse::server::http
