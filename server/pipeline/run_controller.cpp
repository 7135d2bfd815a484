#include "server/pipeline/run_controller.h"

#include <cstdio>
#include <stdexcept>

#include "server/os/wall_clock.h"

namespace uwbfuse::pipeline {

RunController::RunController(server::store::Store& store, Run* run) : store_(store), run_(run), current_(0) {}

std::int64_t RunController::begin(const std::string& name, const std::string& config_json, std::int64_t started_ts_ms) {
  std::lock_guard lock(mu_);
  const std::int64_t id = store_.begin_run(name, started_ts_ms, config_json);
  current_.set(id);
  return id;
}

void RunController::start(std::vector<std::int64_t> point_ids, FixSinks sinks, std::function<void(std::int64_t)> on_finished) {
  if (!run_) return;
  RunOutputs out;
  out.run = &current_;
  out.point_ids = std::move(point_ids);
  out.sinks = std::move(sinks);
  out.record = [this](double t, const char* kind, const std::string& tag, std::string line) {
    store_.submit_measurement(current_.id(), t, kind, tag, std::move(line));
  };
  out.on_finished = [this, on_finished = std::move(on_finished)] {
    std::int64_t id = 0;
    {
      std::lock_guard lock(mu_);
      id = current_.id();
      end_current();
    }
    if (on_finished) on_finished(id);
  };
  run_->start(std::move(out));
}

void RunController::shutdown(const std::function<void()>& flush) {
  // Not under mu_: the Run's thread may be ending the run itself (on_finished) while it is joined.
  if (run_) run_->stop();
  if (flush) flush();
  std::lock_guard lock(mu_);
  end_current();
}

void RunController::end_current() {
  const std::int64_t id = current_.id();
  if (id == 0) return;
  try {
    const auto stored = store_.run(id);
    // Not stored: its start is held back by a full disk; the end is held with it.
    if (!stored || !stored->stopped_ts) store_.end_run(id, server::os::wall_clock_ms());
  } catch (const server::store::StoreUnavailable& e) {
    std::printf("warning: the end of run %lld was not stored: %s; it stays open in the database: once the "
                "database answers again, stop it with POST /api/v1/runs/%lld/stop (docs/api.md)\n",
                static_cast<long long>(id), e.what(), static_cast<long long>(id));
    std::fflush(stdout);
  }
}

server::store::RunInfo RunController::start_run(const std::string& name, const std::string& config_json) {
  std::lock_guard lock(mu_);
  // One run at a time: the one going ends where the new one starts.
  const std::int64_t now = server::os::wall_clock_ms();
  if (const std::int64_t going = current_.id(); going != 0) store_.stop_run(going, now);
  const std::int64_t id = store_.begin_run(name, now, config_json);
  current_.set(id);
  const auto started = store_.run(id);
  if (!started) throw std::runtime_error("run " + std::to_string(id) + " vanished after it was created");
  return *started;
}

std::optional<server::store::RunInfo> RunController::stop_run(std::int64_t id) {
  std::lock_guard lock(mu_);
  // The fixes keep going to the current run even once it is stopped, until another starts.
  if (!store_.stop_run(id, server::os::wall_clock_ms())) return std::nullopt;
  return store_.run(id);
}

void RunController::arrival(const server::store::ArrivalRecord& a) {
  // Another instance's run (a shared PostgreSQL) is scored by that instance.
  if (run_ && a.run == current_.id()) run_->post_arrival({a.run, a.tag, a.ref_point});
}

}  // namespace uwbfuse::pipeline
