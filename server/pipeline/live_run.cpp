#include "server/pipeline/live_run.h"

#include <algorithm>
#include <cmath>

#include "server/obs/health_json.h"
#include "server/pipeline/engine_metrics.h"
#include "server/pipeline/source_metrics.h"
#include "server/os/thread_role.h"
#include "server/pipeline/imu_files.h"
#include "server/pipeline/measurement_fields.h"

namespace uwbfuse::pipeline {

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
  for (auto& s : sources_) s->set_shard(config_.shard);
}

LiveRun::~LiveRun() { stop(); }

void LiveRun::start(RunOutputs outputs) {
  if (started_.exchange(true)) return;
  fusion_ = std::thread(&LiveRun::fusion_loop, this, std::move(outputs));
  for (auto& s : sources_) s->start();
}

void LiveRun::stop() {
  if (stopped_.exchange(true)) return;
  for (auto& s : sources_) s->stop();
  queue_.close();
  if (fusion_.joinable()) fusion_.join();
}

void LiveRun::fusion_loop(RunOutputs outputs) {
  server::os::set_thread_role("uwbfuse-fusion", server::os::ThreadRole::Normal);
  std::vector<fusion::Vec3> points;
  for (const auto& p : config_.reference_points) points.push_back(p.p);
  Loop loop(*this, engine_config_, config_.anchor_monitor, points, outputs);
  for (const auto& [tag, c] : tag_configs_) loop.stage().set_tag_config(tag, c);
  for (const auto& [tag, c] : calibrations_) loop.stage().set_imu_calibration(tag, c);
  ReorderBuffer reorder(config_.reorder_capacity, config_.reorder_window_s);

  // Another shard's measurements never get here: the sources count and skip them.
  auto process = [&](const QueuedMeasurement& q) { loop.feed(q.m); };
  for (const auto& a : config_.anchors) process({-1, drivers::Measurement{a}});

  auto publish_stats = [&](bool force) {
    if (!loop.publish(std::chrono::steady_clock::now(), force)) return;
    std::lock_guard lock(stats_mu_);
    fusion_counters_ = loop.stage().counters();
    reorder_counters_ = reorder.counters();
  };
  loop.apply_changes(clock_.now_s());  // the initial delays, before the first range
  QueuedMeasurement q;
  for (;;) {
    // Short pops: due measurements leave the reorder buffer on time even when nothing arrives.
    loop.apply_changes(clock_.now_s());
    const bool got = queue_.pop(q, std::chrono::milliseconds(10));
    if (got) {
      // A range that will wait in the reorder buffer is fixed now as well, provisionally.
      if (reorder.window_s() > 0.0 && loop.wants_previews()) loop.preview(q.m);
      reorder.push(std::move(q), process);
    }
    reorder.release_due(clock_.now_s(), process);
    if (!got && queue_.closed()) {
      while (queue_.pop(q, std::chrono::milliseconds(0))) reorder.push(std::move(q), process);
      reorder.drain(process);
      break;
    }
    publish_stats(false);
  }
  publish_stats(true);
}

nlohmann::json LiveRun::sources_health() const {
  nlohmann::json sources = nlohmann::json::array();
  for (const auto& source : sources_) {
    const SourceStatus s = source->status();
    const SourceConfig& c = source->config();
    sources.push_back({{"name", s.name},
                       {"parser", s.parser},
                       {"transport", s.transport},
                       {"tag", c.tag},
                       {"state", to_string(s.state)},
                       {"silent_after_s", c.silent_after_s},
                       {"last_error", s.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_error)}});
  }
  nlohmann::json doc = {{"sources", std::move(sources)}};
  obs::Samples samples;
  collect_sources(samples);
  obs::put_health(doc, samples);
  return doc["sources"];
}

void LiveRun::collect_sources(obs::Samples& out) const {
  using namespace source_metrics;
  for (std::size_t i = 0; i < sources_.size(); ++i) {
    const SourceStatus s = sources_[i]->status();
    const obs::Labels l{{"source", s.name}};
    collect_source_counts(s.name, s.bytes, s.messages, s.parser_counters, out);
    out.add(kQueueDrops, queue_.drops_of(static_cast<int>(i)), l);
    out.add(kConnects, s.connects, l);
    out.add(kDisconnects, s.disconnects, l);
    out.add(kFailedAttempts, s.failed_attempts, l);
    out.add(kWriteErrors, s.write_errors, l);
    out.add(kClockResets, s.clock_resets, l);
    out.add(kClockRelearns, s.clock_relearns, l);
    out.add(kSilences, s.silences, l);
    out.add(kSilentReconnects, s.silent_reconnects, l);
    out.add(kTransportDropped, s.transport_dropped, l);
    out.add(kSkippedOtherShard, s.other_shard, l);
    out.add(kBytesRate, s.bytes_per_s, l);
    out.add(kMessagesRate, s.messages_per_s, l);
    out.add(kLastByteAge, s.last_byte_age_s, l);
    out.add(kRetryIn, s.retry_in_s, l);
    for (const SourceState state : {SourceState::Connecting, SourceState::Running, SourceState::Silent,
                                    SourceState::Disconnected, SourceState::BackingOff, SourceState::Finished,
                                    SourceState::Stopped})
      out.add(kState, s.state == state ? 1 : 0, {{"source", s.name}, {"state", to_string(state)}});
  }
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
  if (auto stall = stall_reason()) reasons.push_back(std::move(*stall));
  // Measurements lost or put out of order lately: what the counters say, and what to change.
  const QueueCounters q = queue_.counters();
  ReorderCounters r;
  {
    std::lock_guard lock(stats_mu_);
    r = reorder_counters_;
  }
  const double now = clock_.now_s();
  std::lock_guard lock(overload_mu_);
  if (const std::uint64_t n = queue_drops_.rise(q.dropped_imu + q.dropped_other, now))
    reasons.push_back("the measurement queue has dropped " + std::to_string(n) + " measurements, the last within a minute (capacity " +
                      std::to_string(q.capacity) +
                      "): the fusion thread falls behind its sources; raise queue.capacity for bursts, or split the "
                      "tags over shards (docs/scale-out.md)");
  // A file read as fast as it is taken keeps the buffer full by design, and its lines, in time
  // order, lose nothing by leaving early: only a run of live sources is told.
  const bool live = std::none_of(sources_.begin(), sources_.end(), [](const auto& s) { return s->lossless(); });
  if (const std::uint64_t n = reorder_forced_.rise(r.forced, now); n > 0 && live)
    reasons.push_back("the reorder buffer has been full " + std::to_string(n) + " times, the last within a minute (capacity " +
                      std::to_string(r.capacity) +
                      "): measurements left before reorder.window_s and later ones can arrive out of order; raise "
                      "reorder.capacity above measurements per second x window_s (docs/mqtt.md)");
  return reasons;
}

namespace {

using obs::counter;
using obs::gauge;

constexpr obs::Metric kQueueDepth = gauge("uwbfuse_pipeline_queue_depth", "Measurements waiting in the sources' queue for the fusion thread.", "", "pipeline/queue/depth");
constexpr obs::Metric kQueueCapacity = gauge("uwbfuse_pipeline_queue_capacity", "Capacity of the measurement queue.", "", "pipeline/queue/capacity");
constexpr obs::Metric kQueueHighWater = gauge("uwbfuse_pipeline_queue_high_water", "Most measurements the queue has held at once.", "", "pipeline/queue/high_water");
constexpr obs::Metric kQueueDropped = counter("uwbfuse_pipeline_queue_dropped_total", "Measurements the full queue dropped (IMU samples first).", "pipeline/queue/dropped_{kind}");
constexpr obs::Metric kReorderWaiting = gauge("uwbfuse_pipeline_reorder_waiting", "Measurements held by the reorder buffer.", "", "pipeline/reorder/waiting");
constexpr obs::Metric kReorderCapacity = gauge("uwbfuse_pipeline_reorder_capacity", "Capacity of the reorder buffer.", "", "pipeline/reorder/capacity");
constexpr obs::Metric kReorderForced = counter("uwbfuse_pipeline_reorder_forced_total", "Measurements released before their window because the reorder buffer was full.", "pipeline/reorder/forced");
constexpr obs::Metric kReorderLate = counter("uwbfuse_pipeline_reorder_late_total", "Measurements that arrived after newer ones had been released.", "pipeline/reorder/late");
constexpr obs::Metric kOtherShard = counter("uwbfuse_pipeline_other_shard_measurements_total", "Measurements of tags another shard fuses (skipped).", "pipeline/shard/other_measurements");
constexpr obs::Metric kRangeEpochs = counter("uwbfuse_fusion_range_epochs_total", "Ranging epochs given to the engines.", "pipeline/fusion/range_epochs");
constexpr obs::Metric kImuSamples = counter("uwbfuse_fusion_imu_samples_total", "IMU samples given to the engines.", "pipeline/fusion/imu_samples");
constexpr obs::Metric kFusionFixes = counter("uwbfuse_fusion_fixes_total", "Fixes the engines made.", "pipeline/fusion/fixes");
constexpr obs::Metric kFusionSkipped = counter("uwbfuse_fusion_skipped_total", "Measurements the fusion stage did not use: an anchor with no position, older than the tag's last, TREK1000 raw ranges.", "pipeline/fusion/{reason}");

}  // namespace

nlohmann::json LiveRun::pipeline_health() const {
  nlohmann::json doc = {{"pipeline",
                         {{"reorder", {{"window_s", config_.reorder_window_s}}},
                          {"antenna_delays", to_json(antenna_delays())},
                          {"shard", {{"index", config_.shard.index}, {"count", config_.shard.count}}}}}};
  obs::Samples s;
  collect_pipeline(s);
  obs::put_health(doc, s);
  return doc["pipeline"];
}

void LiveRun::collect_pipeline(obs::Samples& s) const {
  const QueueCounters q = queue_.counters();
  FusionCounters f;
  ReorderCounters r;
  {
    std::lock_guard lock(stats_mu_);
    f = fusion_counters_;
    r = reorder_counters_;
  }
  std::uint64_t other_shard = 0;
  for (const auto& source : sources_) other_shard += source->status().other_shard;
  s.add(kQueueDepth, q.depth);
  s.add(kQueueCapacity, q.capacity);
  s.add(kQueueHighWater, q.high_water);
  s.add(kQueueDropped, q.dropped_imu, {{"kind", "imu"}});
  s.add(kQueueDropped, q.dropped_other, {{"kind", "other"}});
  s.add(kReorderWaiting, r.waiting);
  s.add(kReorderCapacity, r.capacity);
  s.add(kReorderForced, r.forced);
  s.add(kReorderLate, r.late);
  collect_geometry(s);
  s.add(kOtherShard, other_shard);
  s.add(kRangeEpochs, f.range_epochs);
  s.add(kImuSamples, f.imu_samples);
  s.add(kFusionFixes, f.fixes);
  s.add(kFusionSkipped, f.unknown_anchor, {{"reason", "unknown_anchor"}});
  s.add(kFusionSkipped, f.out_of_order, {{"reason", "out_of_order"}});
  s.add(kFusionSkipped, f.raw_ranges_skipped, {{"reason", "raw_ranges_skipped"}});
}

void LiveRun::collect(obs::Samples& s) const {
  collect_sources(s);
  collect_pipeline(s);
  collect_engines(tracking(), s);
}

}  // namespace uwbfuse::pipeline
