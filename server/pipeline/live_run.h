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
#include "server/pipeline/live_config.h"
#include "server/pipeline/live_source.h"
#include "server/pipeline/measurement_queue.h"
#include "server/pipeline/recent_rise.h"
#include "server/pipeline/reorder_buffer.h"
#include "server/pipeline/run_core.h"

namespace uwbfuse::pipeline {

class LiveRun : public RunCore {
 public:
  // Throws ConfigError when a source cannot be built (unknown parser, bad transport) or a
  // calibration or noise file cannot be used (server/pipeline/imu_files.h).
  explicit LiveRun(LiveConfig config);
  ~LiveRun() override;  // stops everything
  LiveRun(const LiveRun&) = delete;
  LiveRun& operator=(const LiveRun&) = delete;

  const LiveConfig& config() const { return config_; }

  // outputs.point_ids[i] is the stored id of config().reference_points[i]. Live inputs never
  // finish by themselves: outputs.on_finished is not called.
  void start(RunOutputs outputs) override;
  // Stops the readers, then lets the fusion thread process everything already queued; every fix
  // made before it returns has reached the sinks. Idempotent.
  void stop() override;

  // The estimator settings of a tag the configuration does not list (the noise files and the
  // site's mirror policy applied), and those of each listed tag (its "tags[i]" entry on top).
  const fusion::TagConfig& engine_config() const { return engine_config_; }
  const std::map<std::string, fusion::TagConfig>& tag_configs() const { return tag_configs_; }

  // Per source: state, counters, rates (see docs/configuration.md). Thread-safe.
  nlohmann::json sources_health() const override;
  // The queue, the reorder buffer, the geometry mailbox and the engine's drop counters. Thread-safe.
  nlohmann::json pipeline_health() const;
  // The sources', the pipeline's and the engines' counters and gauges (source_metrics.h,
  // engine_metrics.h): the numbers of sources_health() and pipeline_health(). Thread-safe.
  void collect(obs::Samples& s) const override;
  // Why the run is not working, in words, each with what to do: every source failing, ranges
  // arriving without fixes (FusionLiveness). Empty when neither. Thread-safe.
  std::vector<std::string> degraded_reasons() const override;

 private:
  void collect_sources(obs::Samples& s) const;
  void collect_pipeline(obs::Samples& s) const;
  void fusion_loop(RunOutputs outputs);

  LiveConfig config_;
  fusion::TagConfig engine_config_;
  std::map<std::string, fusion::TagConfig> tag_configs_;  // by tag
  std::map<std::string, fusion::calibration::ImuCalibration> calibrations_;  // by tag
  RunClock clock_;
  MeasurementQueue queue_;
  std::vector<std::unique_ptr<LiveSource>> sources_;
  std::thread fusion_;
  std::atomic<bool> started_{false}, stopped_{false};

  mutable std::mutex stats_mu_;  // snapshots published by the fusion thread
  FusionCounters fusion_counters_;
  ReorderCounters reorder_counters_;
  mutable std::mutex overload_mu_;  // the two below, polled by health requests
  mutable RecentRise queue_drops_, reorder_forced_;
};

}  // namespace uwbfuse::pipeline
