#pragma once
// A run of the pipeline, simulated (SimRun) or live (LiveRun): its thread turns inputs into fixes
// for the fan-out. RunController (run_controller.h) owns the one Run of `serve` and says which
// stored run its fixes and measurements go to; runs started and stopped over REST, and arrivals,
// reach the Run only through it (the anchor, point and delay edits are posted to it directly).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"
#include "server/obs/metric.h"
#include "server/pipeline/anchor_monitor_report.h"
#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/current_run.h"
#include "server/pipeline/fix_fanout.h"
#include "server/pipeline/reference_tracker.h"
#include "server/pipeline/tracking_report.h"

namespace uwbfuse::pipeline {

class SurveyJob;
class TagDelayJob;

// Called for every measurement, to store it as its recording line(s).
using RecordSink = std::function<void(double t, const char* kind, const std::string& tag, std::string line)>;

// What a Run's thread writes to. `run` is read per fix and per measurement, so a run started over
// REST takes the next one.
struct RunOutputs {
  const CurrentRun* run = nullptr;
  std::vector<std::int64_t> point_ids;  // point_ids[i]: the stored id of the Run's i-th reference point
  FixSinks sinks;
  RecordSink record;
  std::function<void()> on_finished;  // the inputs ended by themselves (the simulation's last event)
};

// "Tag `tag` stands on reference point `ref_point` from now on" (POST /api/v1/runs/{id}/arrivals),
// for the fixes of stored run `run` only.
struct ArrivalNotice {
  std::int64_t run = 0;
  std::string tag;
  std::int64_t ref_point = 0;
};

class Run {
 public:
  virtual ~Run() = default;

  // The live survey the run's thread hands anchor-to-anchor ranges to (not owned); before start().
  virtual void set_survey_job(SurveyJob* job) = 0;
  virtual void start(RunOutputs outputs) = 0;
  // Stops the inputs and joins the thread; every fix made before it returns has reached the
  // sinks. Idempotent.
  virtual void stop() = 0;

  // From request threads; the run's thread takes them at its next loop (geometry_mailbox.h).
  virtual void post_anchors(std::vector<drivers::AnchorPosition> anchors) = 0;
  virtual void post_reference_points(std::vector<ReferencePointRef> points) = 0;
  // The antenna delays in force from the next loop on; before start() the initial set.
  virtual void post_antenna_delays(AntennaDelays delays) = 0;
  virtual void post_arrival(ArrivalNotice arrival) = 0;

  // Thread-safe reads.
  virtual AntennaDelays antenna_delays() const = 0;  // what the run's thread applies now
  virtual TagDelayJob& tag_delay_job() = 0;          // the live tag-delay calibration it feeds
  virtual AnchorMonitorSnapshot anchor_monitor() const = 0;
  virtual TrackingSnapshot tracking() const = 0;     // GET /api/v1/tracking, every 100 ms
  // Why the run is not working, in words, each with what to do; empty when it is.
  virtual std::vector<std::string> degraded_reasons() const = 0;
  // Per source: state and counters (health's `sources`).
  virtual nlohmann::json sources_health() const = 0;
  // The run's counters and gauges (its sources, its pipeline, its engines) for the one registry
  // /metrics and /health are rendered from (server/obs): registered once by serve.
  virtual void collect(obs::Samples& s) const = 0;
};

}  // namespace uwbfuse::pipeline
