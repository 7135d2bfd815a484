#include "server/pipeline/tracking_report.h"

#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace uwbfuse::pipeline {

namespace {

template <class Entry, class Id>
std::int64_t carried_last_ts(const std::vector<Entry>& previous, const Id& id_of, const std::string& id,
                             const RangeTally& now, std::int64_t now_ms, std::map<std::string, const Entry*>& index) {
  if (index.empty())
    for (const auto& e : previous) index.emplace(id_of(e), &e);
  const auto it = index.find(id);
  if (it == index.end()) return now.ranges > 0 ? now_ms : 0;
  const RangeTally& before = id_of.tally(*it->second);
  return now.ranges != before.ranges ? now_ms : it->second->last_ts;
}

struct TagId {
  const std::string& operator()(const TrackingSnapshot::Tag& e) const { return e.t.tag; }
  const RangeTally& tally(const TrackingSnapshot::Tag& e) const { return e.t.ranges; }
};
struct AnchorId {
  const std::string& operator()(const TrackingSnapshot::Anchor& e) const { return e.a.id; }
  const RangeTally& tally(const TrackingSnapshot::Anchor& e) const { return e.a.ranges; }
};

nlohmann::json time_or_null(double t) { return t >= 0.0 ? nlohmann::json(t) : nlohmann::json(nullptr); }
nlohmann::json ts_or_null(std::int64_t ts) { return ts > 0 ? nlohmann::json(ts) : nlohmann::json(nullptr); }

void put_ranges(nlohmann::json& j, const RangeTally& r) {
  j["ranges"] = r.ranges;
  j["ranges_rejected"] = r.rejected;
  j["rejected_share"] = r.ranges > 0 ? nlohmann::json(static_cast<double>(r.rejected) / static_cast<double>(r.ranges))
                                     : nlohmann::json(nullptr);
  j["last_t_s"] = time_or_null(r.last_t);
}

}  // namespace

TrackingSnapshot snapshot_tracking(const FusionStage& stage, const TrackingSnapshot& previous, std::int64_t now_ms) {
  TrackingSnapshot s;
  s.taken_ts = now_ms;
  std::map<std::string, const TrackingSnapshot::Tag*> tags_before;
  for (auto& t : stage.tag_tracking()) {
    const std::int64_t last = carried_last_ts(previous.tags, TagId{}, t.tag, t.ranges, now_ms, tags_before);
    s.tags.push_back({std::move(t), last});
  }
  std::map<std::string, const TrackingSnapshot::Anchor*> anchors_before;
  for (auto& a : stage.anchor_tracking()) {
    const std::int64_t last = carried_last_ts(previous.anchors, AnchorId{}, a.id, a.ranges, now_ms, anchors_before);
    s.anchors.push_back({std::move(a), last});
  }
  return s;
}

nlohmann::json tracking_json(const TrackingSnapshot& s, std::int64_t now_ms) {
  nlohmann::json tags = nlohmann::json::array();
  for (std::size_t i = 0; i < s.tags.size() && i < kMaxTrackedTags; ++i) {
    const TagTracking& t = s.tags[i].t;
    nlohmann::json j{{"tag", t.tag}};
    put_ranges(j, t.ranges);
    j["last_ts"] = ts_or_null(s.tags[i].last_ts);
    j["range_offset_m"] = t.offset.estimated ? nlohmann::json(t.offset.c) : nlohmann::json(nullptr);
    j["range_offset_sigma_m"] = t.offset.estimated ? nlohmann::json(t.offset.sigma) : nlohmann::json(nullptr);
    j["imu_output"] = t.imu_output;
    tags.push_back(std::move(j));
  }
  nlohmann::json anchors = nlohmann::json::array();
  for (const auto& e : s.anchors) {
    nlohmann::json j{{"id", e.a.id}, {"configured", e.a.configured}};
    put_ranges(j, e.a.ranges);
    j["last_ts"] = ts_or_null(e.last_ts);
    anchors.push_back(std::move(j));
  }
  return {{"now_ts", now_ms},
          {"snapshot_ts", ts_or_null(s.taken_ts)},
          {"tags", std::move(tags)},
          {"tags_omitted", s.tags.size() > kMaxTrackedTags ? s.tags.size() - kMaxTrackedTags : 0},
          {"anchors", std::move(anchors)}};
}

}  // namespace uwbfuse::pipeline
