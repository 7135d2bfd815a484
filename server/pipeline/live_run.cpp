#include "server/os/wall_clock.h"
#include "server/pipeline/live_run.h"

#include <cmath>

#include "drivers/recording/jsonl_writer.h"
#include "server/os/thread_role.h"
#include "server/pipeline/imu_files.h"
#include "server/pipeline/measurement_fields.h"
#include "server/pipeline/reference_tracker.h"

namespace uwbfuse::pipeline {

namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

LiveRun::LiveRun(LiveConfig config)
    : config_(std::move(config)),
      engine_config_(site_tag_config(config_, engine_config_with_noise(config_.noise))),
      tag_configs_(listed_tag_configs(config_, engine_config_)),
      queue_(config_.queue_capacity, static_cast<int>(config_.sources.size())) {
  for (const auto& s : config_.sources)
    if (!s.acc_calib.empty() && !calibrations_.count(s.tag))
      calibrations_.emplace(s.tag, load_calibration_files(s.acc_calib, s.gyro_calib));
  for (std::size_t i = 0; i < config_.sources.size(); ++i)
    sources_.push_back(std::make_unique<LiveSource>(config_.sources[i], static_cast<int>(i), queue_, clock_, config_.reconnect));
}

LiveRun::~LiveRun() { stop(); }

void LiveRun::set_event_sink(SourceEventSink sink) {
  for (auto& s : sources_) s->set_event_sink(sink);
}

void LiveRun::start(const CurrentRun& run, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record) {
  if (started_.exchange(true)) return;
  fusion_ = std::thread(&LiveRun::fusion_loop, this, std::cref(run), std::move(point_ids), std::move(sinks), std::move(record));
  for (auto& s : sources_) s->start();
}

void LiveRun::stop() {
  if (stopped_.exchange(true)) return;
  for (auto& s : sources_) s->stop();
  queue_.close();
  if (fusion_.joinable()) fusion_.join();
}

void LiveRun::fusion_loop(const CurrentRun& run, std::vector<std::int64_t> point_ids, FixSinks sinks, RecordSink record) {
  server::os::set_thread_role("uwbfuse-fusion", server::os::ThreadRole::Normal);
  std::vector<ReferencePointRef> refs;
  for (std::size_t i = 0; i < point_ids.size() && i < config_.reference_points.size(); ++i)
    refs.push_back({point_ids[i], config_.reference_points[i].p});
  ReferenceTracker tracker(std::move(refs));
  FusionStage stage(engine_config_);
  stage.set_anchor_monitor(config_.anchor_monitor);
  stage.set_survey_job(survey_);
  for (const auto& [tag, c] : tag_configs_) stage.set_tag_config(tag, c);
  for (const auto& [tag, c] : calibrations_) stage.set_imu_calibration(tag, c);
  FixFanout fanout(run, tracker, std::move(sinks));
  ReorderBuffer reorder(config_.reorder_capacity, config_.reorder_window_s);

  std::string line;
  std::uint64_t other_shard = 0;
  auto process = [&](const QueuedMeasurement& q) {
    const drivers::Measurement& m = q.m;
    // Another instance fuses (and stores) this tag's measurements.
    if (!config_.shard.owns(tag_of(m))) {
      ++other_shard;
      return;
    }
    if (const auto* truth = std::get_if<drivers::TruthPosition>(&m)) tracker.on_truth(*truth);
    if (record) {
      line.clear();
      const double t = time_of(m);
      if (drivers::format_jsonl(m, line)) record(std::isfinite(t) ? t : 0.0, kind_of(m), tag_of(m), line);
    }
    if (tag_delay_job_.active()) tag_delay_job_.observe(m, stage.anchors(), stage.antenna_delays());
    stage.feed(m, fanout);
  };
  for (const auto& a : config_.anchors) process({-1, drivers::Measurement{a}});

  std::uint64_t monitor_revision = ~std::uint64_t{0};
  auto publish_stats = [&] {
    std::lock_guard lock(stats_mu_);
    fusion_counters_ = stage.counters();
    other_shard_ = other_shard;
    liveness_.update(fusion_counters_, std::chrono::steady_clock::now());
    reorder_counters_ = reorder.counters();
    if (stage.anchor_monitor_revision() != monitor_revision) {  // copied only when it changed
      anchor_monitor_ = snapshot_anchor_monitor(stage);
      monitor_revision = stage.anchor_monitor_revision();
    }
    anchor_monitor_.counters = stage.anchor_range_counters();
    tracking_ = snapshot_tracking(stage, tracking_, server::os::wall_clock_ms());
  };
  // An admin's new geometry: the anchors are recorded as announcements (so the recording shows
  // when they changed) and replace the engine's set as a whole.
  auto apply_geometry = [&] {
    GeometryChange change = geometry_.take();
    if (change.anchors) {
      for (const auto& a : *change.anchors)
        if (record) {
          line.clear();
          const drivers::Measurement m{a};
          if (drivers::format_jsonl(m, line)) record(clock_.now_s(), kind_of(m), tag_of(m), line);
        }
      stage.set_anchors(*change.anchors);
    }
    if (change.points) tracker.set_points(std::move(*change.points));
    delays_in_force_.apply(stage, change.delays);
  };
  if (geometry_.pending()) apply_geometry();  // the initial delays, before the first range
  QueuedMeasurement q;
  auto last_publish = std::chrono::steady_clock::now();
  for (;;) {
    // Short pops: due measurements leave the reorder buffer on time even when nothing arrives.
    if (geometry_.pending()) apply_geometry();
    const bool got = queue_.pop(q, std::chrono::milliseconds(10));
    if (got) reorder.push(std::move(q), process);
    reorder.release_due(clock_.now_s(), process);
    if (!got && queue_.closed()) {
      while (queue_.pop(q, std::chrono::milliseconds(0))) reorder.push(std::move(q), process);
      reorder.drain(process);
      break;
    }
    if (std::chrono::steady_clock::now() - last_publish > kTrackingPeriod) {
      publish_stats();
      last_publish = std::chrono::steady_clock::now();
    }
  }
  publish_stats();
}

nlohmann::json LiveRun::sources_health() const {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < sources_.size(); ++i) {
    const SourceStatus s = sources_[i]->status();
    const SourceConfig& c = sources_[i]->config();
    out.push_back({{"name", s.name},
                   {"parser", s.parser},
                   {"transport", s.transport},
                   {"tag", c.tag},
                   {"state", to_string(s.state)},
                   {"retry_in_s", number_or_null(s.retry_in_s)},
                   {"bytes", s.bytes},
                   {"messages", s.messages},
                   {"bytes_per_s", s.bytes_per_s},
                   {"messages_per_s", s.messages_per_s},
                   {"bad_frames", s.parser_counters.bad_frames},
                   {"ignored", s.parser_counters.ignored},
                   {"resyncs", s.parser_counters.resyncs},
                   {"queue_drops", queue_.drops_of(static_cast<int>(i))},
                   {"connects", s.connects},
                   {"disconnects", s.disconnects},
                   {"failed_attempts", s.failed_attempts},
                   {"write_errors", s.write_errors},
                   {"clock_resets", s.clock_resets},
                   {"clock_relearns", s.clock_relearns},
                   {"silent_after_s", c.silent_after_s},
                   {"silences", s.silences},
                   {"silent_reconnects", s.silent_reconnects},
                   {"transport_dropped", s.transport_dropped},
                   {"last_error", s.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_error)},
                   {"last_byte_age_s", number_or_null(s.last_byte_age_s)}});
  }
  return out;
}

AnchorMonitorSnapshot LiveRun::anchor_monitor() const {
  std::lock_guard lock(stats_mu_);
  return anchor_monitor_;
}

TrackingSnapshot LiveRun::tracking() const {
  std::lock_guard lock(stats_mu_);
  return tracking_;
}

std::vector<std::string> LiveRun::degraded_reasons() const {
  std::vector<std::string> reasons;
  std::string failing;
  bool all_failing = !sources_.empty();
  for (const auto& source : sources_) {
    const SourceStatus s = source->status();
    const bool failed = s.state == SourceState::Disconnected || s.state == SourceState::BackingOff ||
                        s.state == SourceState::Silent;
    all_failing = all_failing && failed;
    if (!failed) continue;
    if (!failing.empty()) failing += "; ";
    failing += s.name + " " + to_string(s.state) + (s.last_error.empty() ? "" : " (" + s.last_error + ")");
  }
  if (all_failing)
    reasons.push_back("every source is failing: " + failing +
                      ": check the devices, their cables or gateways, and the transports (docs/configuration.md)");
  std::lock_guard lock(stats_mu_);
  if (auto stall = liveness_.stall_reason(std::chrono::steady_clock::now())) reasons.push_back(std::move(*stall));
  return reasons;
}

nlohmann::json LiveRun::pipeline_health() const {
  const QueueCounters q = queue_.counters();
  const GeometryCounters g = geometry_.counters();
  FusionCounters f;
  ReorderCounters r;
  std::uint64_t other_shard = 0;
  {
    std::lock_guard lock(stats_mu_);
    f = fusion_counters_;
    r = reorder_counters_;
    other_shard = other_shard_;
  }
  return {{"queue", {{"depth", q.depth}, {"capacity", q.capacity}, {"high_water", q.high_water},
                     {"dropped_imu", q.dropped_imu}, {"dropped_other", q.dropped_other}}},
          {"reorder", {{"waiting", r.waiting}, {"capacity", r.capacity}, {"window_s", config_.reorder_window_s},
                       {"forced", r.forced}, {"late", r.late}}},
          {"geometry", {{"anchor_sets", g.anchor_sets}, {"point_sets", g.point_sets}, {"delay_sets", g.delay_sets},
                        {"superseded", g.superseded}}},
          {"antenna_delays", to_json(antenna_delays())},
          {"shard", {{"index", config_.shard.index}, {"count", config_.shard.count}, {"other_measurements", other_shard}}},
          {"fusion", {{"range_epochs", f.range_epochs}, {"imu_samples", f.imu_samples}, {"fixes", f.fixes},
                      {"unknown_anchor", f.unknown_anchor}, {"out_of_order", f.out_of_order},
                      {"raw_ranges_skipped", f.raw_ranges_skipped}}}};
}

}  // namespace uwbfuse::pipeline
