#include "server/obs/health_json.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace uwbfuse::obs {
namespace {

const std::string& label(const Sample& x, std::string_view name) {
  for (const auto& [k, v] : x.labels)
    if (k == name) return v;
  throw std::invalid_argument("metric " + std::string(x.metric->name) + ": health path " + std::string(x.metric->health) +
                              " names label '" + std::string(name) + "' it does not carry");
}

// `key` with each "{label}" replaced by the label's value.
std::string expand(const Sample& x, std::string_view key) {
  std::string out;
  for (std::size_t i = 0; i < key.size();) {
    if (key[i] == '{') {
      const std::size_t end = key.find('}', i);
      if (end == std::string_view::npos) throw std::invalid_argument("health path " + std::string(key) + ": no '}'");
      out += label(x, key.substr(i + 1, end - i - 1));
      i = end + 1;
    } else {
      out += key[i++];
    }
  }
  return out;
}

nlohmann::json value_of(const Sample& x) {
  switch (x.metric->json) {
    case Json::boolean: return x.value != 0;
    case Json::number: return std::isfinite(x.value) ? nlohmann::json(x.value) : nlohmann::json(nullptr);
    case Json::integer:
      if (!std::isfinite(x.value)) return nullptr;
      if (x.value < 0) return static_cast<std::int64_t>(x.value);
      return static_cast<std::uint64_t>(x.value);
  }
  return nullptr;
}

// The element of the array doc[key] whose `field` is `value`, appended when missing.
nlohmann::json& element(nlohmann::json& doc, const std::string& key, const std::string& field, const std::string& value) {
  nlohmann::json& array = doc[key];
  if (!array.is_array()) array = nlohmann::json::array();
  for (auto& e : array)
    if (e.is_object() && e.contains(field) && e[field] == value) return e;
  array.push_back({{field, value}});
  return array.back();
}

}  // namespace

void put_health(nlohmann::json& doc, const Samples& s) {
  for (const Sample& x : s.all()) {
    const std::string_view path = x.metric->health;
    if (path.empty() || x.metric->kind == Kind::histogram) continue;
    nlohmann::json* node = &doc;
    std::size_t start = 0;
    for (;;) {
      const std::size_t slash = path.find('/', start);
      const std::string_view segment = path.substr(start, slash == std::string_view::npos ? path.npos : slash - start);
      if (slash == std::string_view::npos) {
        if (!node->is_object()) *node = nlohmann::json::object();
        (*node)[expand(x, segment)] = value_of(x);
        break;
      }
      if (!node->is_object()) *node = nlohmann::json::object();
      if (const std::size_t open = segment.find('['); open != std::string_view::npos) {
        const std::size_t eq = segment.find('=', open), close = segment.find(']', open);
        if (eq == std::string_view::npos || close == std::string_view::npos || eq > close)
          throw std::invalid_argument("health path " + std::string(path) + ": malformed [field=label]");
        node = &element(*node, expand(x, segment.substr(0, open)), std::string(segment.substr(open + 1, eq - open - 1)),
                        label(x, segment.substr(eq + 1, close - eq - 1)));
      } else {
        node = &(*node)[expand(x, segment)];
      }
      start = slash + 1;
    }
  }
}

}  // namespace uwbfuse::obs
