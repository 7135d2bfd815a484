#pragma once
// An anchor layout as the anchor_versions table keeps it (a JSON array of {"id","x","y","z"}, m),
// and whether two layouts are the same: shared by both stores' put_anchors.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"

namespace uwbfuse::server::store {

inline bool same_layout(const std::vector<drivers::AnchorPosition>& a, const std::vector<drivers::AnchorPosition>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].id != b[k].id || a[k].p != b[k].p) return false;
  return true;
}

inline std::string layout_text(const std::vector<drivers::AnchorPosition>& anchors) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& a : anchors) arr.push_back({{"id", a.id}, {"x", a.p.x()}, {"y", a.p.y()}, {"z", a.p.z()}});
  return arr.dump();
}

// Unreadable text gives no anchors rather than an error: a version is history, not input.
inline std::vector<drivers::AnchorPosition> layout_from_text(const std::string& text) {
  std::vector<drivers::AnchorPosition> out;
  const auto arr = nlohmann::json::parse(text, nullptr, false);
  if (arr.is_array())
    for (const auto& a : arr)
      out.push_back({a.value("id", ""), {a.value("x", 0.0), a.value("y", 0.0), a.value("z", 0.0)}});
  return out;
}

}  // namespace uwbfuse::server::store
