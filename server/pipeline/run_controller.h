#pragma once
// The one owner of `serve`'s runs: which stored run the fixes and measurements go to (CurrentRun,
// read per fix by the Run's thread), starting and stopping runs for the REST API, arrivals handed
// to the Run, and the end of the current run at shutdown or when the simulation ends. Every
// endpoint and the dashboard learn "the current run" from here (health's `run`, /stats).
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/api/run_control.h"
#include "server/pipeline/current_run.h"
#include "server/pipeline/run.h"
#include "server/store/store.h"

namespace uwbfuse::pipeline {

class RunController : public server::api::RunControl {
 public:
  // `run`: the pipeline (not owned; may be null where there is none, as in the REST tests).
  explicit RunController(server::store::Store& store, Run* run = nullptr);

  // The first run, once serve has bound its port and built its inputs, so a serve that cannot
  // start leaves no run behind: stored (at `started_ts_ms`, wall clock ms) and made current.
  std::int64_t begin(const std::string& name, const std::string& config_json, std::int64_t started_ts_ms);
  // Starts the Run's thread writing to the current run. `on_finished(id)` is told after the
  // inputs ended by themselves and that run was ended.
  void start(std::vector<std::int64_t> point_ids, FixSinks sinks,
             std::function<void(std::int64_t)> on_finished = nullptr);
  // Shutdown: stops the Run (every fix it made reaches the sinks), `flush`es the store, then ends
  // the current run, unless it was stopped already (a REST stop, the simulation's end).
  void shutdown(const std::function<void()>& flush);

  // server::api::RunControl
  std::int64_t current_run() override { return current_.id(); }
  server::store::RunInfo start_run(const std::string& name, const std::string& config_json) override;
  std::optional<server::store::RunInfo> stop_run(std::int64_t id) override;
  void arrival(const server::store::ArrivalRecord& a) override;

  const CurrentRun& current() const { return current_; }

 private:
  // Ends the current run unless it was stopped already; under mu_.
  void end_current();

  server::store::Store& store_;
  Run* run_;
  std::mutex mu_;  // one start, stop or end at a time
  CurrentRun current_;
};

}  // namespace uwbfuse::pipeline
