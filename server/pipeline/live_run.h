#pragma once
// `serve` with real devices: one LiveSource (reader thread) per configured source, all pushing
// into ONE bounded MeasurementQueue, consumed by ONE fusion thread (ReorderBuffer -> FusionStage
// -> FixFanout -> store / hub), so the engines stay single-threaded. The run clock is
// steady_clock seconds since the LiveRun was made.
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "server/obs/metric.h"
#include "server/pipeline/anchor_monitor_report.h"
#include "server/pipeline/tracking_report.h"
#include "server/pipeline/current_run.h"
#include "server/pipeline/fix_fanout.h"
#include "server/pipeline/fusion_liveness.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/delays_in_force.h"
#include "server/pipeline/geometry_mailbox.h"
#include "server/pipeline/tag_delay_job.h"
#include "server/pipeline/live_config.h"
#include "server/pipeline/live_source.h"
#include "server/pipeline/measurement_queue.h"
#include "server/pipeline/reorder_buffer.h"
#include "server/pipeline/sim_run.h"

namespace uwbfuse::pipeline {

class LiveRun {
 public:
  // Throws ConfigError when a source cannot be built (unknown parser, bad transport) or a
  // calibration or noise file cannot be used (server/pipeline/imu_files.h).
  explicit LiveRun(LiveConfig config);
  ~LiveRun();  // stops everything
  LiveRun(const LiveRun&) = delete;
  LiveRun& operator=(const LiveRun&) = delete;

  const LiveConfig& config() const { return config_; }

  // The live survey the fusion thread hands anchor-to-anchor ranges to (not owned); before start().
  void set_survey_job(SurveyJob* job) { survey_ = job; }
  // point_ids[i] is the stored id of config().reference_points[i].
  void start(const CurrentRun& run, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record);
  // Stops the readers, then lets the fusion thread process everything already queued; every fix
  // made before it returns has reached the sinks. Idempotent.
  void stop();

  // An admin changed the anchors / reference points (REST): the fusion thread switches to them
  // at its next loop (engines restart on the new geometry). Thread-safe, never blocks for long.
  void post_anchors(std::vector<drivers::AnchorPosition> anchors) { geometry_.post_anchors(std::move(anchors)); }
  void post_reference_points(std::vector<ReferencePointRef> points) { geometry_.post_points(std::move(points)); }
  // The antenna delays in force from the next loop on (FusionStage::set_antenna_delays). Before
  // start() they are the initial set.
  void post_antenna_delays(AntennaDelays delays) { geometry_.post_delays(std::move(delays)); }
  // The delays the fusion thread applies now. Thread-safe.
  AntennaDelays antenna_delays() const { return delays_in_force_.get(); }
  // The live tag-delay calibration, fed by the fusion thread. Thread-safe.
  TagDelayJob& tag_delay_job() { return tag_delay_job_; }

  // The estimator settings of a tag the configuration does not list (the noise files and the
  // site's mirror policy applied), and those of each listed tag (its "tags[i]" entry on top).
  const fusion::TagConfig& engine_config() const { return engine_config_; }
  const std::map<std::string, fusion::TagConfig>& tag_configs() const { return tag_configs_; }

  // Per source: state, counters, rates (see docs/configuration.md). Thread-safe.
  nlohmann::json sources_health() const;
  // The queue, the reorder buffer and the engine's drop counters. Thread-safe.
  nlohmann::json pipeline_health() const;
  // The sources', the pipeline's and the engines' counters and gauges (source_metrics.h,
  // engine_metrics.h): the numbers of sources_health() and pipeline_health(). Thread-safe.
  void collect(obs::Samples& s) const;
  // The moved-anchor monitor, as of the fusion thread's last publication (every 100 ms). Thread-safe.
  AnchorMonitorSnapshot anchor_monitor() const;
  // The tag and anchor lists (GET /api/v1/tracking), as of the last snapshot (every 100 ms). Thread-safe.
  TrackingSnapshot tracking() const;
  // Why the run is not working, in words, each with what to do: every source failing, ranges
  // arriving without fixes (FusionLiveness). Empty when neither. Thread-safe.
  std::vector<std::string> degraded_reasons() const;

 private:
  void collect_sources(obs::Samples& s) const;
  void collect_pipeline(obs::Samples& s) const;
  void fusion_loop(const CurrentRun& run, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record);

  LiveConfig config_;
  fusion::TagConfig engine_config_;
  std::map<std::string, fusion::TagConfig> tag_configs_;  // by tag
  std::map<std::string, fusion::calibration::ImuCalibration> calibrations_;  // by tag
  GeometryMailbox geometry_;
  SurveyJob* survey_ = nullptr;
  TagDelayJob tag_delay_job_;
  DelaysInForce delays_in_force_;
  RunClock clock_;
  MeasurementQueue queue_;
  std::vector<std::unique_ptr<LiveSource>> sources_;
  std::thread fusion_;
  std::atomic<bool> started_{false}, stopped_{false};

  mutable std::mutex stats_mu_;  // snapshots published by the fusion thread
  FusionCounters fusion_counters_;
  std::uint64_t other_shard_ = 0;  // measurements of tags another shard fuses (skipped)
  ReorderCounters reorder_counters_;
  AnchorMonitorSnapshot anchor_monitor_;
  TrackingSnapshot tracking_;
  FusionLiveness liveness_;
};

}  // namespace uwbfuse::pipeline
