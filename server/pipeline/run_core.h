#pragma once
// What SimRun and LiveRun share: the mailbox the REST API posts changes to, the delays in force,
// the live tag-delay job, the snapshots the run's thread publishes for health and tracking, and,
// on the run's thread, the one way a measurement is recorded and fed to the engines and a posted
// change applied (RunCore::Loop). Each run adds only its inputs and its pacing.
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "fusion/engine/tag_config.h"
#include "fusion/survey/moved_anchor_monitor.h"
#include "server/obs/metric.h"
#include "server/pipeline/delays_in_force.h"
#include "server/pipeline/fusion_liveness.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/geometry_mailbox.h"
#include "server/pipeline/run.h"
#include "server/pipeline/tag_delay_job.h"

namespace uwbfuse::pipeline {

class RunCore : public Run {
 public:
  void set_survey_job(SurveyJob* job) override { survey_ = job; }
  void post_anchors(std::vector<drivers::AnchorPosition> anchors) override { geometry_.post_anchors(std::move(anchors)); }
  void post_reference_points(std::vector<ReferencePointRef> points) override { geometry_.post_points(std::move(points)); }
  void post_antenna_delays(AntennaDelays delays) override { geometry_.post_delays(std::move(delays)); }
  void post_arrival(ArrivalNotice a) override { geometry_.post_arrival({a.run, std::move(a.tag), a.ref_point}); }
  AntennaDelays antenna_delays() const override { return delays_in_force_.get(); }
  TagDelayJob& tag_delay_job() override { return tag_delay_job_; }
  AnchorMonitorSnapshot anchor_monitor() const override;
  TrackingSnapshot tracking() const override;
  GeometryCounters geometry_counters() const { return geometry_.counters(); }

 protected:
  RunCore() = default;
  // Ranges arriving without a fix of quality ok for too long (FusionLiveness): the reason, or none.
  std::optional<std::string> stall_reason() const;
  // The mailbox's counters (sets and arrivals posted, superseded, refused): health's
  // pipeline.geometry and their /metrics families.
  void collect_geometry(obs::Samples& s) const;

  // The run thread's part, made on that thread and used only there.
  class Loop {
   public:
    // `points`: the run's reference points in path order, paired with outputs.point_ids.
    Loop(RunCore& core, const fusion::TagConfig& engine, const fusion::survey::MovedAnchorConfig& monitor,
         const std::vector<fusion::Vec3>& points, RunOutputs& outputs);
    FusionStage& stage() { return stage_; }
    // Records `m` (at its own time) and feeds it to the engines, the truth to the tracker.
    void feed(const drivers::Measurement& m);
    // A range report's provisional fix, if the outputs take them (FixSinks::preview): before the
    // report waits in the reorder buffer. Changes nothing.
    void preview(const drivers::Measurement& m);
    bool wants_previews() const { return fanout_.wants_previews(); }
    // A change the REST API posted, if one waits: anchors are recorded at `t` (when they took
    // effect) and replace the engines' set; then the points, the arrivals and the delays.
    void apply_changes(double t);
    // The snapshots for the request threads, when kTrackingPeriod passed since the last (and
    // always with `force`, at the end of the run). True when it published.
    bool publish(std::chrono::steady_clock::time_point now, bool force = false);

   private:
    void record(const drivers::Measurement& m, double t);

    RunCore& core_;
    ReferenceTracker tracker_;
    FusionStage stage_;
    FixFanout fanout_;
    RecordSink record_;
    std::string line_;
    std::uint64_t monitor_revision_ = ~std::uint64_t{0};
    std::chrono::steady_clock::time_point last_publish_{};
  };

 private:
  GeometryMailbox geometry_;
  SurveyJob* survey_ = nullptr;
  TagDelayJob tag_delay_job_;
  DelaysInForce delays_in_force_;
  mutable std::mutex status_mu_;  // the snapshots below, published by the run's thread
  AnchorMonitorSnapshot anchor_monitor_;
  TrackingSnapshot tracking_;
  FusionLiveness liveness_;
};

}  // namespace uwbfuse::pipeline
