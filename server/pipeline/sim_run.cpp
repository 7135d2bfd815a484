#include "server/pipeline/sim_run.h"

#include <chrono>
#include <string_view>

#include "server/obs/health_json.h"
#include "server/os/thread_role.h"
#include "server/pipeline/engine_metrics.h"
#include "server/pipeline/kit_decoder.h"
#include "server/pipeline/source_metrics.h"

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

void SimRun::start(RunOutputs outputs) {
  running_ = true;
  thread_ = std::thread(&SimRun::run, this, std::move(outputs));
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

void SimRun::run(RunOutputs outputs) {
  server::os::set_thread_role("uwbfuse-sim", server::os::ThreadRole::Normal);
  drivers::sim::PaperDevices devices(devices_config_);
  const std::vector<fusion::Vec3> points(devices.reference_points().begin(), devices.reference_points().end());
  Loop loop(*this, options_.engine, options_.anchor_monitor, points, outputs);
  KitDecoder decoder(devices);

  loop.apply_changes(0.0);  // the initial delays, before the first range
  for (const auto& a : devices.anchor_positions()) loop.feed(drivers::Measurement{a});
  const drivers::MeasurementSink on_measurement = [&loop](const drivers::Measurement& m) { loop.feed(m); };

  const auto start = std::chrono::steady_clock::now();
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
    loop.apply_changes(event.t);
    decoder.feed(event, on_measurement);
    {
      std::lock_guard lock(status_mu_);
      uwb_status_.counters = decoder.uwb_parser().counters();
      imu_status_.counters = decoder.imu_parser().counters();
      (event.kind == drivers::sim::DeviceEvent::Kind::ImuBytes ? imu_status_ : uwb_status_).last_t = event.t;
    }
    loop.publish(std::chrono::steady_clock::now());
  }
  loop.publish(std::chrono::steady_clock::now(), true);  // the run's last ranges
  if (finished_ && outputs.on_finished) outputs.on_finished();
}

std::vector<std::string> SimRun::degraded_reasons() const {
  if (auto stall = stall_reason()) return {std::move(*stall)};
  return {};
}

const char* SimRun::state() const { return finished_ ? "finished" : running_ ? "running" : "stopped"; }

nlohmann::json SimRun::sources_health() const {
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
  collect_geometry(s);
  collect_engines(tracking(), s);
}

}  // namespace uwbfuse::pipeline
