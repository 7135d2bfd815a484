#include "server/pipeline/fusion_stage.h"

#include <limits>
#include <utility>

#include "server/pipeline/range_input.h"

namespace uwbfuse::pipeline {

FusionStage::FusionStage(fusion::TagConfig default_config) : default_config_(std::move(default_config)) {}

void FusionStage::set_tag_config(const std::string& tag, const fusion::TagConfig& config) {
  setups_[tag].config = config;
  tags_.erase(tag);  // its state was estimated under the old settings
}

const fusion::TagConfig& FusionStage::config_for(const std::string& tag) const {
  const auto it = setups_.find(tag);
  return it != setups_.end() && it->second.config ? *it->second.config : default_config_;
}

void FusionStage::set_anchors(const std::vector<drivers::AnchorPosition>& anchors) {
  anchors_ = anchors;
  anchor_positions_.clear();
  for (const auto& a : anchors_) anchor_positions_.push_back(a.p);
  tags_.clear();
  rebuild_monitor();  // its residuals were against the old geometry
}

void FusionStage::set_anchor_monitor(const fusion::survey::MovedAnchorConfig& config,
                                     fusion::survey::MovedAnchorPriors priors) {
  monitor_config_ = config;
  monitor_priors_ = std::move(priors);
  rebuild_monitor();
}

void FusionStage::rebuild_monitor() {
  alarms_before_ += monitor_.status().counters.alarms_raised;
  std::vector<fusion::survey::MonitoredAnchor> anchors;
  for (const auto& a : anchors_) anchors.push_back({a.id, a.p});
  monitor_ = fusion::survey::MovedAnchorMonitor(std::move(anchors), monitor_config_, monitor_priors_);
  ++monitor_builds_;
  anchor_ranges_.alarms_raised = alarms_before_;
}

void FusionStage::on_anchor_range(const drivers::InterAnchorRange& r) {
  if (survey_ && survey_->collecting()) survey_->on_anchor_range(r);
  using fusion::survey::AnchorRangeResult;
  ++anchor_ranges_.received;
  switch (monitor_.add(r.t, r.from, r.to, r.d)) {
    case AnchorRangeResult::Used: ++anchor_ranges_.used; break;
    case AnchorRangeResult::UnknownAnchor: ++anchor_ranges_.unknown_anchor; break;
    case AnchorRangeResult::SameAnchor: ++anchor_ranges_.same_anchor; break;
    case AnchorRangeResult::BadValue: ++anchor_ranges_.bad_value; break;
    case AnchorRangeResult::OutOfOrder: ++anchor_ranges_.out_of_order; break;
  }
  anchor_ranges_.alarms_raised = alarms_before_ + monitor_.status().counters.alarms_raised;
}

void FusionStage::upsert_anchor(const drivers::AnchorPosition& a) {
  auto next = anchors_;
  bool found = false;
  for (auto& existing : next)
    if (existing.id == a.id) {
      if (existing.p == a.p) return;  // repeated announcement: nothing changes
      existing.p = a.p;
      found = true;
    }
  if (!found) next.push_back(a);
  set_anchors(next);
}

int FusionStage::anchor_index(const std::string& id) const {
  for (std::size_t i = 0; i < anchors_.size(); ++i)
    if (anchors_[i].id == id) return static_cast<int>(i);
  return -1;
}

FusionStage::TagState& FusionStage::engine_for(const std::string& tag) {
  auto it = tags_.find(tag);
  if (it == tags_.end()) {
    std::optional<fusion::calibration::ImuCalibration> calibration = default_calibration_;
    if (const auto c = setups_.find(tag); c != setups_.end() && c->second.calibration) calibration = c->second.calibration;
    it = tags_.emplace(tag, TagState{fusion::TagEngine(anchor_positions_, config_for(tag)),
                                     -std::numeric_limits<double>::infinity(), calibration})
             .first;
    if (node_sink_for_) it->second.engine.set_node_sink(node_sink_for_(tag));
  }
  return it->second;
}

fusion::FixBatch FusionStage::on_ranges(const drivers::RangeReport& r) {
  if (r.raw) {
    ++counters_.raw_ranges_skipped;
    return {};
  }
  if (anchors_.empty()) {
    ++counters_.before_anchors;
    return {};
  }
  fusion::RangeEpoch epoch;
  epoch.t = r.t;
  for (int i = 0; i < r.n && epoch.n < fusion::kMaxAnchors; ++i) {
    int k = anchor_index(r.ranges[i].anchor);
    if (k < 0) {
      ++counters_.unknown_anchor;
      continue;
    }
    epoch.ranges[epoch.n++] = to_range(r.ranges[i], k);
  }
  TagState& s = engine_for(r.tag);
  if (r.t < s.last_t) {
    ++counters_.out_of_order;
    return {};
  }
  s.last_t = r.t;
  ++counters_.range_epochs;
  return s.engine.add_ranges(epoch);
}

fusion::FixBatch FusionStage::on_imu(const drivers::ImuReport& m) {
  if (anchors_.empty()) {  // no engine can exist before the geometry is known
    ++counters_.before_anchors;
    return {};
  }
  TagState& s = engine_for(m.tag);
  if (m.t < s.last_t) {
    ++counters_.out_of_order;
    return {};
  }
  s.last_t = m.t;
  ++counters_.imu_samples;
  const fusion::ImuSample raw{m.t, m.acc, m.gyro};
  return s.engine.add_imu(s.calibration ? s.calibration->apply(raw) : raw);
}

}  // namespace uwbfuse::pipeline
