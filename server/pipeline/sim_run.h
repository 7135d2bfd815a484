#pragma once
// `serve --sim paper`: the simulated kit, paced at `speed` times real time, on its own thread,
// through the real parsers, clock alignment, the engine and the fan-out.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <nlohmann/json.hpp>

#include "server/obs/metric.h"
#include <thread>
#include <vector>

#include "drivers/measurement.h"
#include "drivers/sim/paper_devices.h"
#include "fusion/engine/tag_config.h"
#include "fusion/sim/paper_setup.h"
#include "server/pipeline/anchor_monitor_report.h"
#include "server/pipeline/tracking_report.h"
#include "server/pipeline/current_run.h"
#include "server/pipeline/fix_fanout.h"
#include "server/pipeline/fusion_liveness.h"
#include "server/pipeline/geometry_mailbox.h"
#include "server/pipeline/survey_job.h"
#include "server/pipeline/delays_in_force.h"
#include "server/pipeline/geometry_mailbox.h"
#include "server/pipeline/tag_delay_job.h"

namespace uwbfuse::pipeline {

struct SimRunOptions {
  fusion::sim::PaperScenarioConfig scenario;
  double speed = 1.0;  // simulated seconds per real second
  fusion::TagConfig engine = fusion::sim::paper_tag_config();  // the known setup of the simulated table
  fusion::survey::MovedAnchorConfig anchor_monitor;
};

// Called for every measurement, to store it as its recording line(s).
using RecordSink = std::function<void(double t, const char* kind, const std::string& tag, std::string line)>;

class SimRun {
 public:
  explicit SimRun(SimRunOptions options);
  ~SimRun();  // stops the thread
  SimRun(const SimRun&) = delete;
  SimRun& operator=(const SimRun&) = delete;

  std::vector<drivers::AnchorPosition> anchors() const;
  std::vector<fusion::Vec3> reference_points() const;  // path order
  // The live survey the fusion thread hands anchor-to-anchor ranges to (not owned); before start().
  void set_survey_job(SurveyJob* job) { survey_ = job; }

  // point_ids[i] is the stored id of reference_points()[i].
  void start(const CurrentRun& run, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record,
             std::function<void()> on_finished);
  // Stops the inputs and joins the thread; every fix made before it returns has reached the sinks.
  void stop();
  bool finished() const { return finished_; }

  // An admin changed the anchors / reference points (REST): the simulation thread's engines use
  // them from its next event on (the simulated devices stay where they are). Thread-safe.
  void post_anchors(std::vector<drivers::AnchorPosition> anchors) { geometry_.post_anchors(std::move(anchors)); }
  void post_reference_points(std::vector<ReferencePointRef> points) { geometry_.post_points(std::move(points)); }
  // The antenna delays in force from the next loop on (FusionStage::set_antenna_delays). Before
  // start() they are the initial set.
  void post_antenna_delays(AntennaDelays delays) { geometry_.post_delays(std::move(delays)); }
  // The delays the fusion thread applies now. Thread-safe.
  AntennaDelays antenna_delays() const { return delays_in_force_.get(); }
  // The live tag-delay calibration, fed by the fusion thread. Thread-safe.
  TagDelayJob& tag_delay_job() { return tag_delay_job_; }
  GeometryCounters geometry_counters() const { return geometry_.counters(); }

  // The sources' state and counters, for /api/v1/health. Thread-safe.
  nlohmann::json health() const;
  // The sources' and the engines' counters and gauges (source_metrics.h, engine_metrics.h). Thread-safe.
  void collect(obs::Samples& s) const;
  // The moved-anchor monitor as of the last simulated event. Thread-safe.
  AnchorMonitorSnapshot anchor_monitor() const;
  // The tag and anchor lists (GET /api/v1/tracking), as of the last snapshot (every 100 ms). Thread-safe.
  TrackingSnapshot tracking() const;
  // Ranges arriving without fixes (an admin's anchors that fix no position): the reason, or
  // empty. Thread-safe.
  std::vector<std::string> degraded_reasons() const;

 private:
  struct SourceStatus {
    drivers::ParserCounters counters;
    double last_t = 0;  // run clock of the last message, s
  };
  const char* state() const;
  void collect_sources(obs::Samples& s) const;
  void run(const CurrentRun& current, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record,
           std::function<void()> on_finished);

  SimRunOptions options_;
  GeometryMailbox geometry_;
  SurveyJob* survey_ = nullptr;
  TagDelayJob tag_delay_job_;
  DelaysInForce delays_in_force_;
  drivers::sim::PaperDevicesConfig devices_config_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable wake_;
  bool stop_requested_ = false;
  std::atomic<bool> finished_{false};
  std::atomic<bool> running_{false};
  mutable std::mutex status_mu_;
  SourceStatus uwb_status_, imu_status_;
  AnchorMonitorSnapshot anchor_monitor_;
  TrackingSnapshot tracking_;
  FusionLiveness liveness_;
};

}  // namespace uwbfuse::pipeline
