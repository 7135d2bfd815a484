#include "server/pipeline/run_core.h"

#include <cmath>

#include "drivers/recording/jsonl_writer.h"
#include "server/os/wall_clock.h"
#include "server/pipeline/measurement_fields.h"

namespace uwbfuse::pipeline {

namespace {

using obs::counter;

constexpr obs::Metric kGeometrySets = counter("uwbfuse_pipeline_geometry_sets_total", "Anchor, reference-point and antenna-delay sets handed to the fusion thread.", "pipeline/geometry/{kind}_sets");
constexpr obs::Metric kGeometrySuperseded = counter("uwbfuse_pipeline_geometry_superseded_total", "Sets (and arrivals of one tag) replaced by a newer one before the fusion thread took them.", "pipeline/geometry/superseded");
constexpr obs::Metric kGeometryArrivals = counter("uwbfuse_pipeline_geometry_arrivals_total", "Arrivals at reference points (POST /api/v1/runs/{id}/arrivals) handed to the fusion thread.", "pipeline/geometry/arrivals");
constexpr obs::Metric kGeometryArrivalsDropped = counter("uwbfuse_pipeline_geometry_arrivals_dropped_total", "Arrivals refused because too many tags' arrivals were waiting for the fusion thread.", "pipeline/geometry/arrivals_dropped");

std::vector<ReferencePointRef> stored_points(const std::vector<fusion::Vec3>& points, const std::vector<std::int64_t>& ids) {
  std::vector<ReferencePointRef> refs;
  for (std::size_t i = 0; i < ids.size() && i < points.size(); ++i) refs.push_back({ids[i], points[i]});
  return refs;
}

}  // namespace

AnchorMonitorSnapshot RunCore::anchor_monitor() const {
  std::lock_guard lock(status_mu_);
  return anchor_monitor_;
}

TrackingSnapshot RunCore::tracking() const {
  std::lock_guard lock(status_mu_);
  return tracking_;
}

void RunCore::collect_geometry(obs::Samples& s) const {
  const GeometryCounters g = geometry_.counters();
  s.add(kGeometrySets, g.anchor_sets, {{"kind", "anchor"}});
  s.add(kGeometrySets, g.point_sets, {{"kind", "point"}});
  s.add(kGeometrySets, g.delay_sets, {{"kind", "delay"}});
  s.add(kGeometrySuperseded, g.superseded);
  s.add(kGeometryArrivals, g.arrivals);
  s.add(kGeometryArrivalsDropped, g.arrivals_dropped);
}

std::optional<std::string> RunCore::stall_reason() const {
  std::lock_guard lock(status_mu_);
  return liveness_.stall_reason(std::chrono::steady_clock::now());
}

RunCore::Loop::Loop(RunCore& core, const fusion::TagConfig& engine, const fusion::survey::MovedAnchorConfig& monitor,
                    const std::vector<fusion::Vec3>& points, RunOutputs& outputs)
    : core_(core),
      tracker_(stored_points(points, outputs.point_ids)),
      stage_(engine),
      fanout_(*outputs.run, tracker_, std::move(outputs.sinks)),
      record_(std::move(outputs.record)) {
  stage_.set_anchor_monitor(monitor);
  stage_.set_survey_job(core_.survey_);
}

void RunCore::Loop::record(const drivers::Measurement& m, double t) {
  if (!record_) return;
  line_.clear();
  if (drivers::format_jsonl(m, line_)) record_(std::isfinite(t) ? t : 0.0, kind_of(m), tag_of(m), line_);
}

void RunCore::Loop::feed(const drivers::Measurement& m) {
  if (const auto* truth = std::get_if<drivers::TruthPosition>(&m)) tracker_.on_truth(*truth);
  record(m, time_of(m));
  if (core_.tag_delay_job_.active()) core_.tag_delay_job_.observe(m, stage_.anchors(), stage_.antenna_delays());
  stage_.feed(m, fanout_);
}

void RunCore::Loop::preview(const drivers::Measurement& m) {
  const auto* r = std::get_if<drivers::RangeReport>(&m);
  if (!r || !fanout_.wants_previews()) return;
  if (const auto f = stage_.preview(*r)) fanout_.preview(r->tag, *f);
}

void RunCore::Loop::apply_changes(double t) {
  if (!core_.geometry_.pending()) return;
  GeometryChange change = core_.geometry_.take();
  if (change.anchors) {
    // Recorded as announcements, so the recording shows when they changed.
    for (const auto& a : *change.anchors) record(drivers::Measurement{a}, t);
    stage_.set_anchors(*change.anchors);
  }
  if (change.points) tracker_.set_points(std::move(*change.points));
  for (const auto& a : change.arrivals) tracker_.arrive(a.tag, a.ref_point, a.run);
  core_.delays_in_force_.apply(stage_, change.delays);
}

bool RunCore::Loop::publish(std::chrono::steady_clock::time_point now, bool force) {
  if (!force && now - last_publish_ < kTrackingPeriod) return false;
  last_publish_ = now;
  std::lock_guard lock(core_.status_mu_);
  core_.liveness_.update(stage_.counters(), now);
  if (stage_.anchor_monitor_revision() != monitor_revision_) {  // copied only when it changed
    core_.anchor_monitor_ = snapshot_anchor_monitor(stage_);
    monitor_revision_ = stage_.anchor_monitor_revision();
  }
  core_.anchor_monitor_.counters = stage_.anchor_range_counters();
  core_.tracking_ = snapshot_tracking(stage_, core_.tracking_, server::os::wall_clock_ms());
  return true;
}

}  // namespace uwbfuse::pipeline
