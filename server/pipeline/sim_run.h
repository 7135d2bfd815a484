#pragma once
// `serve --sim paper`: the simulated kit, paced at `speed` times real time, on its own thread,
// through the real parsers, clock alignment, the engine and the fan-out.
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "drivers/sim/paper_devices.h"
#include "fusion/engine/tag_config.h"
#include "fusion/sim/paper_setup.h"
#include "server/pipeline/run_core.h"

namespace uwbfuse::pipeline {

struct SimRunOptions {
  fusion::sim::PaperScenarioConfig scenario;
  double speed = 1.0;  // simulated seconds per real second
  fusion::TagConfig engine = fusion::sim::paper_tag_config();  // the known setup of the simulated table
  fusion::survey::MovedAnchorConfig anchor_monitor;
};

class SimRun : public RunCore {
 public:
  explicit SimRun(SimRunOptions options);
  ~SimRun() override;  // stops the thread
  SimRun(const SimRun&) = delete;
  SimRun& operator=(const SimRun&) = delete;

  std::vector<drivers::AnchorPosition> anchors() const;
  std::vector<fusion::Vec3> reference_points() const;  // path order

  // outputs.point_ids[i] is the stored id of reference_points()[i]; outputs.on_finished is called
  // after the simulation's last event.
  void start(RunOutputs outputs) override;
  void stop() override;
  bool finished() const { return finished_; }

  // The simulated sources' state and counters, for /api/v1/health. Thread-safe.
  nlohmann::json sources_health() const override;
  // The sources', the geometry mailbox's and the engines' counters and gauges (source_metrics.h,
  // engine_metrics.h). Thread-safe.
  void collect(obs::Samples& s) const override;
  // Ranges arriving without fixes (an admin's anchors that fix no position): the reason, or
  // empty. Thread-safe.
  std::vector<std::string> degraded_reasons() const override;

 private:
  struct SourceStatus {
    drivers::ParserCounters counters;
    double last_t = 0;  // run clock of the last message, s
  };
  const char* state() const;
  void collect_sources(obs::Samples& s) const;
  void run(RunOutputs outputs);

  SimRunOptions options_;
  drivers::sim::PaperDevicesConfig devices_config_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable wake_;
  bool stop_requested_ = false;
  std::atomic<bool> finished_{false};
  std::atomic<bool> running_{false};
  mutable std::mutex status_mu_;
  SourceStatus uwb_status_, imu_status_;
};

}  // namespace uwbfuse::pipeline
