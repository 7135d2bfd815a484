#include "server/pipeline/engine_metrics.h"

#include <limits>

namespace uwbfuse::pipeline {
namespace {

using obs::counter;
using obs::gauge;
using obs::Json;

constexpr obs::Metric kRangesGated = counter("uwbfuse_engine_ranges_gated_total", "Ranges the output filter's gate rejected (NLOS, outliers).", "engines[tag=tag]/ranges_gated");
constexpr obs::Metric kRangesDownweighted = counter("uwbfuse_engine_ranges_downweighted_total", "Ranges the robust weight or the first-path diagnostic trusted less.", "engines[tag=tag]/ranges_downweighted");
constexpr obs::Metric kBadEpochs = counter("uwbfuse_engine_bad_epochs_total", "Ranging epochs refused (invalid ranges or anchors, time going back).", "engines[tag=tag]/bad_epochs");
constexpr obs::Metric kBadImu = counter("uwbfuse_engine_bad_imu_total", "IMU samples refused (non-finite, out of order).", "engines[tag=tag]/bad_imu");
constexpr obs::Metric kUwbFailures = counter("uwbfuse_engine_uwb_failures_total", "Ranging cycles without a UWB-only fix.", "engines[tag=tag]/uwb_failures");
constexpr obs::Metric kTrackStarts = counter("uwbfuse_engine_track_starts_total", "Range-only track (re)started from a multilateration.", "engines[tag=tag]/track_starts");
constexpr obs::Metric kTrackReopens = counter("uwbfuse_engine_track_reopens_total", "Range-only track covariance reopened (residuals too large for it).", "engines[tag=tag]/track_reopens");
constexpr obs::Metric kImuStarts = counter("uwbfuse_engine_imu_starts_total", "UWB/IMU filter bank started.", "engines[tag=tag]/imu_starts");
constexpr obs::Metric kImuDrops = counter("uwbfuse_engine_imu_drops_total", "UWB/IMU filter reset: dropped for disagreeing with the ranges or the track.", "engines[tag=tag]/imu_drops");
constexpr obs::Metric kZupts = counter("uwbfuse_engine_zupts_total", "Zero-velocity updates applied to the output filter.", "engines[tag=tag]/zupts");
constexpr obs::Metric kImuOutput = gauge("uwbfuse_engine_imu_output", "1 while the tag's fused fixes come from the UWB/IMU filter (0: the range-only track).", "", "engines[tag=tag]/imu_output", Json::boolean);
constexpr obs::Metric kOffset = gauge("uwbfuse_engine_range_offset_meters", "The output filter's common range offset c of the tag, m (absent while not estimated).", "meters", "engines[tag=tag]/range_offset_m", Json::number);
constexpr obs::Metric kOffsetSigma = gauge("uwbfuse_engine_range_offset_sigma_meters", "The standard deviation of c, m.", "meters", "engines[tag=tag]/range_offset_sigma_m", Json::number);
constexpr obs::Metric kBias = gauge("uwbfuse_engine_anchor_bias_meters", "The output filter's range bias of the anchor beyond c, m.", "meters", "engines[tag=tag]/anchor_biases[anchor=anchor]/b_m", Json::number);
constexpr obs::Metric kBiasSigma = gauge("uwbfuse_engine_anchor_bias_sigma_meters", "The standard deviation of that bias, m.", "meters", "engines[tag=tag]/anchor_biases[anchor=anchor]/sigma_m", Json::number);

}  // namespace

void collect_engines(const TrackingSnapshot& s, obs::Samples& m) {
  constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < s.tags.size() && i < kMaxTrackedTags; ++i) {
    const TagTracking& t = s.tags[i].t;
    const obs::Labels tag{{"tag", t.tag}};
    const fusion::EngineCounters& c = t.engine;
    m.add(kRangesGated, c.ranges_gated, tag);
    m.add(kRangesDownweighted, c.ranges_downweighted, tag);
    m.add(kBadEpochs, c.bad_epochs, tag);
    m.add(kBadImu, c.bad_imu, tag);
    m.add(kUwbFailures, c.uwb_failures, tag);
    m.add(kTrackStarts, c.track_starts, tag);
    m.add(kTrackReopens, c.track_reopens, tag);
    m.add(kImuStarts, c.imu_starts, tag);
    m.add(kImuDrops, c.imu_drops, tag);
    m.add(kZupts, c.zupts, tag);
    m.add(kImuOutput, t.imu_output ? 1 : 0, tag);
    m.add(kOffset, t.offset.estimated ? t.offset.c : kUnknown, tag);
    m.add(kOffsetSigma, t.offset.estimated ? t.offset.sigma : kUnknown, tag);
    for (const AnchorBias& b : t.biases) {
      m.add(kBias, b.b, {{"tag", t.tag}, {"anchor", b.anchor}});
      m.add(kBiasSigma, b.sigma, {{"tag", t.tag}, {"anchor", b.anchor}});
    }
  }
}

}  // namespace uwbfuse::pipeline
