#include "server/pipeline/fusion_stage.h"

#include <algorithm>
#include <iterator>
#include <limits>
#include <utility>

#include "server/pipeline/range_input.h"

namespace uwbfuse::pipeline {

FusionStage::FusionStage(fusion::TagConfig default_config) : default_config_(std::move(default_config)) {}

void FusionStage::set_tag_config(const std::string& tag, const fusion::TagConfig& config) {
  setups_[tag].config = config;
  drop_engine(tag);  // its state was estimated under the old settings
}

const fusion::TagConfig& FusionStage::config_for(const std::string& tag) const {
  const auto it = setups_.find(tag);
  return it != setups_.end() && it->second.config ? *it->second.config : default_config_;
}

void FusionStage::set_anchors(const std::vector<drivers::AnchorPosition>& anchors) {
  anchors_ = anchors;
  anchor_positions_.clear();
  for (const auto& a : anchors_) anchor_positions_.push_back(a.p);
  anchor_tally_of_.clear();
  for (const auto& a : anchors_) anchor_tally_of_.push_back(&anchor_tallies_[a.id]);
  resolve_anchor_delays();
  drop_engines();
  rebuild_monitor();  // its residuals were against the old geometry
}

void FusionStage::resolve_anchor_delays() {
  anchor_delay_m_.assign(anchors_.size(), 0.0);
  for (std::size_t i = 0; i < anchors_.size(); ++i)
    if (const auto it = delays_.anchors.find(anchors_[i].id); it != delays_.anchors.end())
      anchor_delay_m_[i] = it->second.delta_m;
}

double FusionStage::tag_delay(const std::string& tag) const {
  const auto it = delays_.tags.find(tag);
  return it == delays_.tags.end() ? 0.0 : it->second.delta_m;
}

namespace {
// Only a changed delta changes a range; a new sigma or source alone restarts nothing.
bool same_deltas(const std::map<std::string, DeviceDelay, std::less<>>& a,
                 const std::map<std::string, DeviceDelay, std::less<>>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                    [](const auto& x, const auto& y) { return x.first == y.first && x.second.delta_m == y.second.delta_m; });
}
}  // namespace

void FusionStage::set_antenna_delays(const AntennaDelays& delays) {
  const bool anchors_changed = !same_deltas(delays.anchors, delays_.anchors);
  delays_ = delays;
  if (anchors_changed) {
    resolve_anchor_delays();
    drop_engines();
    rebuild_monitor();
    return;
  }
  std::vector<std::string> changed;
  for (const auto& [tag, state] : tags_)
    if (state.delay_m != tag_delay(tag)) changed.push_back(tag);
  for (const auto& tag : changed) drop_engine(tag);
}

namespace {
void add_counts(fusion::EngineCounters& sum, const fusion::EngineCounters& c) {
  sum.bad_epochs += c.bad_epochs;
  sum.bad_imu += c.bad_imu;
  sum.uwb_failures += c.uwb_failures;
  sum.ranges_gated += c.ranges_gated;
  sum.ranges_downweighted += c.ranges_downweighted;
  sum.track_starts += c.track_starts;
  sum.track_reopens += c.track_reopens;
  sum.imu_starts += c.imu_starts;
  sum.imu_drops += c.imu_drops;
  sum.zupts += c.zupts;
}
}  // namespace

void FusionStage::drop_engine(const std::string& tag) {
  const auto it = tags_.find(tag);
  if (it == tags_.end()) return;
  add_counts(retired_[tag], it->second.engine.counters());
  tags_.erase(it);
}

void FusionStage::drop_engines() {
  for (const auto& [tag, state] : tags_) add_counts(retired_[tag], state.engine.counters());
  tags_.clear();
}

fusion::EngineCounters FusionStage::engine_totals(const std::string& tag) const {
  fusion::EngineCounters sum;
  if (const auto it = retired_.find(tag); it != retired_.end()) add_counts(sum, it->second);
  if (const auto it = tags_.find(tag); it != tags_.end()) add_counts(sum, it->second.engine.counters());
  return sum;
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
  using fusion::survey::AnchorRangeResult;
  ++anchor_ranges_.received;
  // Unknown ids pass through uncorrected: the monitor counts them as such.
  const int i = anchor_index(r.from), j = anchor_index(r.to);
  const double d = r.d - (i >= 0 ? anchor_delay_m_[i] : 0.0) - (j >= 0 ? anchor_delay_m_[j] : 0.0);
  // The survey sees what the monitor sees: the delays in force taken out (its common bias is then
  // what they leave).
  if (survey_ && survey_->collecting()) {
    drivers::InterAnchorRange corrected = r;
    corrected.d = d;
    survey_->on_anchor_range(corrected);
  }
  switch (monitor_.add(r.t, r.from, r.to, d)) {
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
                                     -std::numeric_limits<double>::infinity(), calibration, tag_delay(tag),
                                     &tag_tallies_[tag]})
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
  TagState& s = engine_for(r.tag);
  int unknown = 0;
  const fusion::RangeEpoch epoch = epoch_of(r, s, unknown);
  counters_.unknown_anchor += static_cast<std::uint64_t>(unknown);
  if (r.t < s.last_t) {
    ++counters_.out_of_order;
    return {};
  }
  s.last_t = r.t;
  ++counters_.range_epochs;
  fusion::FixBatch batch = s.engine.add_ranges(epoch);
  tally_epoch(s, epoch);
  return batch;
}

fusion::RangeEpoch FusionStage::epoch_of(const drivers::RangeReport& r, const TagState& s, int& unknown) const {
  fusion::RangeEpoch epoch;
  epoch.t = r.t;
  for (int i = 0; i < r.n && epoch.n < fusion::kMaxAnchors; ++i) {
    int k = anchor_index(r.ranges[i].anchor);
    if (k < 0) {
      ++unknown;
      continue;
    }
    fusion::Range& range = epoch.ranges[epoch.n++] = to_range(r.ranges[i], k);
    range.d -= anchor_delay_m_[static_cast<std::size_t>(k)] + s.delay_m;
  }
  return epoch;
}

std::optional<fusion::Fix> FusionStage::preview(const drivers::RangeReport& r) const {
  if (r.raw || anchors_.empty()) return std::nullopt;
  const auto it = tags_.find(r.tag);
  if (it == tags_.end() || !(r.t > it->second.last_t)) return std::nullopt;
  int unknown = 0;
  return it->second.engine.preview_ranges(epoch_of(r, it->second, unknown));
}

void FusionStage::tally_epoch(TagState& s, const fusion::RangeEpoch& epoch) {
  const auto& gated = s.engine.counters().ranges_gated_by_anchor;
  for (int i = 0; i < epoch.n; ++i) {
    const int k = epoch.ranges[i].anchor;
    RangeTally& a = *anchor_tally_of_[static_cast<std::size_t>(k)];
    ++a.ranges;
    a.last_t = epoch.t;
    if (k < fusion::kCountedAnchors) {
      const auto j = static_cast<std::size_t>(k);
      const long newly = gated[j] - s.gated_seen[j];
      a.rejected += static_cast<std::uint64_t>(newly);
      s.tally->rejected += static_cast<std::uint64_t>(newly);
      s.gated_seen[j] = gated[j];
    }
  }
  s.tally->ranges += static_cast<std::uint64_t>(epoch.n);
  if (epoch.n > 0) s.tally->last_t = epoch.t;
}

std::vector<TagTracking> FusionStage::tag_tracking() const {
  std::vector<TagTracking> out;
  for (const auto& [tag, tally] : tag_tallies_) {
    TagTracking t{tag, tally, {}, false, engine_totals(tag), {}};
    if (const auto it = tags_.find(tag); it != tags_.end()) {
      t.offset = it->second.engine.range_offset();
      t.imu_output = it->second.engine.imu_output();
      const fusion::AnchorBiasEstimate b = it->second.engine.anchor_biases();
      for (int k = 0; k < b.n && k < static_cast<int>(anchors_.size()); ++k)
        if (b.has[static_cast<std::size_t>(k)])
          t.biases.push_back({anchors_[static_cast<std::size_t>(k)].id, b.b[static_cast<std::size_t>(k)],
                              b.sigma[static_cast<std::size_t>(k)]});
    }
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<AnchorTracking> FusionStage::anchor_tracking() const {
  std::vector<AnchorTracking> out;
  for (const auto& a : anchors_) out.push_back({a.id, anchor_tallies_.at(a.id), true});
  for (const auto& [id, tally] : anchor_tallies_)
    if (anchor_index(id) < 0) out.push_back({id, tally, false});
  return out;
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
