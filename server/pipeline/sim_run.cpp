#include "server/os/wall_clock.h"
#include "server/pipeline/sim_run.h"

#include "server/obs/health_json.h"
#include "server/pipeline/engine_metrics.h"
#include "server/pipeline/source_metrics.h"

#include <chrono>

#include "drivers/recording/jsonl_writer.h"
#include "server/os/thread_role.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/kit_decoder.h"
#include "server/pipeline/measurement_fields.h"
#include "server/pipeline/reference_tracker.h"

namespace uwbfuse::pipeline {


SimRun::SimRun(SimRunOptions options) : options_(std::move(options)) {
  devices_config_.scenario = options_.scenario;
}

SimRun::~SimRun() { stop(); }

std::vector<drivers::AnchorPosition> SimRun::anchors() const {
  return drivers::sim::PaperDevices(devices_config_).anchor_positions();
}

std::vector<fusion::Vec3> SimRun::reference_points() const {
  drivers::sim::PaperDevices devices(devices_config_);
  return {devices.reference_points().begin(), devices.reference_points().end()};
}

void SimRun::start(const CurrentRun& current, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record,
                   std::function<void()> on_finished) {
  running_ = true;
  thread_ = std::thread(&SimRun::run, this, std::cref(current), std::move(point_ids), std::move(sinks), std::move(record),
                        std::move(on_finished));
}

void SimRun::stop() {
  {
    std::lock_guard lock(mu_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

void SimRun::run(const CurrentRun& current, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record,
                 std::function<void()> on_finished) {
  server::os::set_thread_role("uwbfuse-sim", server::os::ThreadRole::Normal);
  drivers::sim::PaperDevices devices(devices_config_);
  std::vector<ReferencePointRef> refs;
  for (std::size_t i = 0; i < point_ids.size() && i < devices.reference_points().size(); ++i)
    refs.push_back({point_ids[i], devices.reference_points()[i]});
  ReferenceTracker tracker(std::move(refs));
  FusionStage stage(options_.engine);
  stage.set_anchor_monitor(options_.anchor_monitor);
  stage.set_survey_job(survey_);
  FixFanout fanout(current, tracker, std::move(sinks));
  KitDecoder decoder(devices);

  std::string line;
  auto keep = [&](const drivers::Measurement& m) {
    if (!record) return;
    line.clear();
    if (drivers::format_jsonl(m, line)) record(time_of(m), kind_of(m), tag_of(m), line);
  };
  auto apply_geometry = [&](double t) {
    GeometryChange change = geometry_.take();
    if (change.anchors) {
      for (const auto& a : *change.anchors) {  // recorded at the time they took effect
        const drivers::Measurement m{a};
        line.clear();
        if (record && drivers::format_jsonl(m, line)) record(t, kind_of(m), tag_of(m), line);
      }
      stage.set_anchors(*change.anchors);
    }
    if (change.points) tracker.set_points(std::move(*change.points));
    delays_in_force_.apply(stage, change.delays);
  };
  if (geometry_.pending()) apply_geometry(0.0);  // the initial delays, before the first range
  for (const auto& a : devices.anchor_positions()) {
    const drivers::Measurement m{a};
    keep(m);
    stage.feed(m, fanout);
  }
  const drivers::MeasurementSink on_measurement = [&](const drivers::Measurement& m) {
    if (const auto* truth = std::get_if<drivers::TruthPosition>(&m)) tracker.on_truth(*truth);
    keep(m);
    if (tag_delay_job_.active()) tag_delay_job_.observe(m, stage.anchors(), stage.antenna_delays());
    stage.feed(m, fanout);
  };

  std::uint64_t monitor_revision = ~std::uint64_t{0};
  const auto start = std::chrono::steady_clock::now();
  // A snapshot of every tag and anchor per event would cost more than the event: one per period.
  auto last_tracking = start - kTrackingPeriod;
  drivers::sim::DeviceEvent event;
  for (;;) {
    if (!devices.next(event)) {
      finished_ = true;
      break;
    }
    const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(event.t / options_.speed));
    {
      std::unique_lock lock(mu_);
      if (wake_.wait_until(lock, due, [this] { return stop_requested_; })) break;
    }
    if (geometry_.pending()) apply_geometry(event.t);
    decoder.feed(event, on_measurement);
    std::lock_guard lock(status_mu_);
    uwb_status_.counters = decoder.uwb_parser().counters();
    imu_status_.counters = decoder.imu_parser().counters();
    (event.kind == drivers::sim::DeviceEvent::Kind::ImuBytes ? imu_status_ : uwb_status_).last_t = event.t;
    if (stage.anchor_monitor_revision() != monitor_revision) {  // copied only when it changed
      anchor_monitor_ = snapshot_anchor_monitor(stage);
      monitor_revision = stage.anchor_monitor_revision();
    }
    anchor_monitor_.counters = stage.anchor_range_counters();
    const auto now = std::chrono::steady_clock::now();
    liveness_.update(stage.counters(), now);
    if (now - last_tracking >= kTrackingPeriod) {
      tracking_ = snapshot_tracking(stage, tracking_, server::os::wall_clock_ms());
      last_tracking = now;
    }
  }
  {
    std::lock_guard lock(status_mu_);
    tracking_ = snapshot_tracking(stage, tracking_, server::os::wall_clock_ms());  // the run's last ranges
  }
  if (finished_ && on_finished) on_finished();
}

AnchorMonitorSnapshot SimRun::anchor_monitor() const {
  std::lock_guard lock(status_mu_);
  return anchor_monitor_;
}

TrackingSnapshot SimRun::tracking() const {
  std::lock_guard lock(status_mu_);
  return tracking_;
}

std::vector<std::string> SimRun::degraded_reasons() const {
  std::lock_guard lock(status_mu_);
  if (auto stall = liveness_.stall_reason(std::chrono::steady_clock::now())) return {std::move(*stall)};
  return {};
}

const char* SimRun::state() const { return finished_ ? "finished" : running_ ? "running" : "stopped"; }

nlohmann::json SimRun::health() const {
  const char* state = this->state();
  auto source = [&](const char* name, const char* parser) {
    return nlohmann::json{{"name", name}, {"parser", parser}, {"transport", "sim"}, {"state", state}};
  };
  nlohmann::json doc = {{"sources", nlohmann::json::array({source("sim-uwb", "trek1000"), source("sim-imu", "sc-ahrs-100d2")})}};
  obs::Samples s;
  collect_sources(s);
  obs::put_health(doc, s);
  return doc["sources"];
}

void SimRun::collect_sources(obs::Samples& s) const {
  SourceStatus uwb, imu;
  {
    std::lock_guard lock(status_mu_);
    uwb = uwb_status_;
    imu = imu_status_;
  }
  const char* now = state();
  for (const auto& [name, st] : {std::pair<const char*, const SourceStatus&>{"sim-uwb", uwb}, {"sim-imu", imu}}) {
    collect_source_counts(name, st.counters.bytes, st.counters.messages, st.counters, s);
    s.add(source_metrics::kLastT, st.last_t, {{"source", name}});
    for (const char* state : {"running", "finished", "stopped"})
      s.add(source_metrics::kState, std::string_view(now) == state ? 1 : 0, {{"source", name}, {"state", state}});
  }
}

void SimRun::collect(obs::Samples& s) const {
  collect_sources(s);
  collect_engines(tracking(), s);
}

}  // namespace uwbfuse::pipeline
