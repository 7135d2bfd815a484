#pragma once
// Device measurements (string ids) in, fixes out: one TagEngine per tag, anchors mapped to the
// engine's indices. The one engine path shared by `serve` and `replay`, so both give the same
// fixes for the same measurements.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "drivers/measurement.h"
#include "fusion/calibration/imu_calibration.h"
#include "fusion/engine/tag_engine.h"
#include "fusion/survey/moved_anchor_monitor.h"
#include "server/pipeline/survey_job.h"
#include "server/pipeline/antenna_delays.h"

namespace uwbfuse::pipeline {

struct FusionCounters {
  std::uint64_t range_epochs = 0;
  std::uint64_t imu_samples = 0;
  std::uint64_t fixes = 0;
  std::uint64_t fixes_ok = 0;          // of those, quality ok (not degraded, not a re-initialisation)
  std::uint64_t unknown_anchor = 0;    // ranges to an anchor id with no known position (dropped)
  std::uint64_t before_anchors = 0;    // measurements before any anchor position was known (dropped)
  std::uint64_t raw_ranges_skipped = 0;  // TREK1000 `mr` reports: the bias-corrected `mc` is used
  std::uint64_t out_of_order = 0;      // measurements older than the tag's last one (dropped)
};

// Anchor-to-anchor ranges given to the moved-anchor monitor, over the whole run (the monitor
// itself starts again with every new anchor set).
struct AnchorRangeCounters {
  std::uint64_t received = 0;
  std::uint64_t used = 0;
  std::uint64_t unknown_anchor = 0;   // an anchor id with no known position
  std::uint64_t same_anchor = 0;      // from and to the same anchor
  std::uint64_t bad_value = 0;        // non-finite time or range, range <= 0 or over 10 km
  std::uint64_t out_of_order = 0;     // more than 1 s older than the newest anchor range
  std::uint64_t alarms_raised = 0;
};

// The ranges behind the tag and anchor lists (GET /api/v1/tracking), over the run: kept by tag and
// anchor id, so they go on when engines restart (new anchors, delays or settings).
struct RangeTally {
  std::uint64_t ranges = 0;    // given to the engines
  std::uint64_t rejected = 0;  // of those, refused by the output filter's gate (NLOS, outliers)
  double last_t = -1.0;        // s on the run's clock of the newest (-1: none yet)
};

// The output filter's range bias of one anchor beyond the tag's common offset c.
struct AnchorBias {
  std::string anchor;
  double b = 0.0;      // m
  double sigma = 0.0;  // m
};

// One tag as the tag list shows it: its ranges and the output filter's common range offset.
struct TagTracking {
  std::string tag;
  RangeTally ranges;
  fusion::RangeOffsetEstimate offset;  // not estimated while the tag has no engine
  bool imu_output = false;             // the fused fixes come from the UWB/IMU filter
  // Summed over every engine the tag had in the run (engines restart on new anchors, delays or
  // settings), so the counts never go down; ranges_gated_by_anchor is not summed.
  fusion::EngineCounters engine;
  std::vector<AnchorBias> biases;  // the anchors with a bias state, in the engine's anchor order
};

struct AnchorTracking {
  std::string id;
  RangeTally ranges;
  bool configured = false;  // in the current anchor set (false: ranged before, since replaced)
};

class FusionStage {
 public:
  // `default_config`: the estimator settings of every tag not given its own (set_tag_config).
  explicit FusionStage(fusion::TagConfig default_config = {});

  // `tag`'s estimator settings (its lever arm, mirror policy, height, ... in full: the caller
  // starts from the default and changes what differs). A tag whose engine exists restarts with
  // them at its next measurement.
  void set_tag_config(const std::string& tag, const fusion::TagConfig& config);
  // The settings `tag`'s engine is (or will be) made with: its own, else the default.
  const fusion::TagConfig& config_for(const std::string& tag) const;
  const fusion::TagConfig& default_config() const { return default_config_; }

  // The IMU calibration X' = T*K*(X - B) applied to every sample of `tag` before its engine sees
  // it (docs/imu-calibration.md); the one without a tag applies to every tag that has none.
  // Before the first measurement (engines pick theirs up when they are made).
  void set_imu_calibration(const fusion::calibration::ImuCalibration& c) { default_calibration_ = c; }
  void set_imu_calibration(const std::string& tag, const fusion::calibration::ImuCalibration& c) {
    setups_[tag].calibration = c;
  }

  // Replaces the anchor set (engines restart: their state refers to the old geometry).
  void set_anchors(const std::vector<drivers::AnchorPosition>& anchors);
  const std::vector<drivers::AnchorPosition>& anchors() const { return anchors_; }

  // The devices' antenna delays, subtracted from every range before the engines and the
  // moved-anchor monitor see it (a range between i and j reads long by delta_i + delta_j). A
  // device whose delay changes restarts what depends on it: the engines of a changed tag (all of
  // them for a changed anchor) and the monitor for a changed anchor, because their range offset
  // and bias states, and the monitor's medians, were estimated on the old ranges; an estimate
  // stepping by a whole delay would read as outliers. No measurement is dropped: the next one
  // starts the new engine. The estimator's own offset c and anchor biases absorb what remains.
  void set_antenna_delays(const AntennaDelays& delays);
  const AntennaDelays& antenna_delays() const { return delays_; }

  // Feeds one measurement in time order; calls emit(tag, fix) for each fix it yields.
  // AnchorPosition messages update the anchor set; inter-anchor ranges go to the moved-anchor
  // monitor; truth is ignored.
  template <class Emit>
  void feed(const drivers::Measurement& m, Emit&& emit) {
    fusion::FixBatch batch;
    const std::string* tag = nullptr;
    if (const auto* r = std::get_if<drivers::RangeReport>(&m)) {
      tag = &r->tag;
      batch = on_ranges(*r);
    } else if (const auto* imu = std::get_if<drivers::ImuReport>(&m)) {
      tag = &imu->tag;
      batch = on_imu(*imu);
    } else if (const auto* a = std::get_if<drivers::AnchorPosition>(&m)) {
      upsert_anchor(*a);
      return;
    } else if (const auto* ar = std::get_if<drivers::InterAnchorRange>(&m)) {
      on_anchor_range(*ar);
      return;
    } else {
      return;
    }
    for (int i = 0; i < batch.n; ++i) {
      emit(*tag, batch.fixes[i]);
      if (batch.fixes[i].quality == fusion::FixQuality::Ok) ++counters_.fixes_ok;
    }
    counters_.fixes += static_cast<std::uint64_t>(batch.n);
  }

  // The fused fix range report `r` would give if it were fed now (TagEngine::preview_ranges):
  // for a provisional fix while it waits for older measurements. Changes nothing; none for a tag
  // without an engine or a report not newer than its last.
  std::optional<fusion::Fix> preview(const drivers::RangeReport& r) const;

  const FusionCounters& counters() const { return counters_; }

  // The moved-anchor monitor (docs/commissioning.md): one per anchor set, made again with these
  // settings whenever the anchors change (a survey's per-pair sigmas and common bias in `priors`).
  void set_anchor_monitor(const fusion::survey::MovedAnchorConfig& config, fusion::survey::MovedAnchorPriors priors = {});
  const fusion::survey::MovedAnchorMonitor& anchor_monitor() const { return monitor_; }
  // Changes whenever the monitor's status does (a new evaluation or a new monitor).
  std::uint64_t anchor_monitor_revision() const { return (monitor_builds_ << 32) + monitor_.status().evaluations; }
  const AnchorRangeCounters& anchor_range_counters() const { return anchor_ranges_; }

  // Every tag and anchor that ranged (and every configured anchor), by id.
  std::vector<TagTracking> tag_tracking() const;
  std::vector<AnchorTracking> anchor_tracking() const;

  // The live survey (survey_job.h): while it collects, every anchor-to-anchor range goes to it
  // first, as received. Not owned; must outlive the stage.
  void set_survey_job(SurveyJob* job) { survey_ = job; }

  // Offline smoothing (`replay --smooth`): every engine this stage creates (a new tag, or a new
  // anchor set) reports its filter nodes to node_sink_for(tag). The sink must outlive the stage.
  using NodeSinkFor = std::function<fusion::smoother::NodeSink*(const std::string& tag)>;
  void set_node_sinks(NodeSinkFor node_sink_for) { node_sink_for_ = std::move(node_sink_for); }

 private:
  struct TagState {
    fusion::TagEngine engine;
    double last_t;
    std::optional<fusion::calibration::ImuCalibration> calibration;  // looked up once, not per sample
    double delay_m = 0.0;  // the tag's antenna delay, m (looked up once, not per range)
    RangeTally* tally = nullptr;  // in tag_tallies_ (map nodes stay put)
    // The engine's ranges_gated_by_anchor already added to the anchors' tallies.
    std::array<long, fusion::kCountedAnchors> gated_seen{};
  };

  fusion::FixBatch on_ranges(const drivers::RangeReport& r);
  fusion::FixBatch on_imu(const drivers::ImuReport& s);
  void upsert_anchor(const drivers::AnchorPosition& a);
  void on_anchor_range(const drivers::InterAnchorRange& r);
  void rebuild_monitor();
  void resolve_anchor_delays();
  void tally_epoch(TagState& s, const fusion::RangeEpoch& epoch);
  // r's ranges with the engine's anchor indices, the antenna delays taken off; `unknown` counts
  // the ranges to anchors with no known position (left out).
  fusion::RangeEpoch epoch_of(const drivers::RangeReport& r, const TagState& s, int& unknown) const;
  double tag_delay(const std::string& tag) const;
  TagState& engine_for(const std::string& tag);
  // Ends a tag's engine (or all of them), keeping its counters for the run's totals.
  void drop_engine(const std::string& tag);
  void drop_engines();
  fusion::EngineCounters engine_totals(const std::string& tag) const;
  int anchor_index(const std::string& id) const;

  // What one tag's engine is made with; a part left unset is the stage's default.
  struct TagSetup {
    std::optional<fusion::TagConfig> config;
    std::optional<fusion::calibration::ImuCalibration> calibration;
  };

  fusion::TagConfig default_config_;
  std::vector<drivers::AnchorPosition> anchors_;
  std::vector<fusion::Vec3> anchor_positions_;
  AntennaDelays delays_;
  std::vector<double> anchor_delay_m_;  // per anchor index, m (resolved when anchors or delays change)
  std::map<std::string, TagState, std::less<>> tags_;
  std::map<std::string, fusion::EngineCounters, std::less<>> retired_;  // counters of ended engines, by tag
  std::optional<fusion::calibration::ImuCalibration> default_calibration_;
  std::map<std::string, TagSetup, std::less<>> setups_;  // by tag
  FusionCounters counters_;
  NodeSinkFor node_sink_for_;
  fusion::survey::MovedAnchorConfig monitor_config_;
  fusion::survey::MovedAnchorPriors monitor_priors_;
  fusion::survey::MovedAnchorMonitor monitor_{{}};
  std::uint64_t monitor_builds_ = 0;
  std::uint64_t alarms_before_ = 0;   // raised by the monitors of earlier anchor sets
  AnchorRangeCounters anchor_ranges_;
  std::map<std::string, RangeTally, std::less<>> tag_tallies_;
  std::map<std::string, RangeTally, std::less<>> anchor_tallies_;
  std::vector<RangeTally*> anchor_tally_of_;  // per anchor index, into anchor_tallies_
  SurveyJob* survey_ = nullptr;
};

}  // namespace uwbfuse::pipeline
