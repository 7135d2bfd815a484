#pragma once
// The server's IMU jobs (POST /api/v1/imu/calibration and /allan, GET /api/v1/imu/jobs/{id};
// docs/api.md "IMU tools"): uploaded files are parsed on the request's thread (so a bad file is a
// 400 naming its line), then the calibration or the Allan analysis, the same code the CLI runs,
// runs on one worker thread of its own. Bounded: one job at a time (another start is a 409 until
// it ends) and the newest kKeptJobs finished jobs with their results; older ones are forgotten.
// On destruction a running job is abandoned at its next progress step and the thread joined.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "server/api/imu_job_control.h"

namespace uwbfuse::imu {

class ImuJobs : public server::api::ImuJobControl {
 public:
  static constexpr std::size_t kKeptJobs = 8;
  // The first malformed lines named in a 400 (the count says how many more).
  static constexpr std::size_t kReportedLineErrors = 5;

  ImuJobs();
  ~ImuJobs() override;
  ImuJobs(const ImuJobs&) = delete;
  ImuJobs& operator=(const ImuJobs&) = delete;

  server::api::ControlAnswer start_calibration(const nlohmann::json& body) override;
  server::api::ControlAnswer start_allan(const nlohmann::json& body) override;
  std::optional<nlohmann::json> job(std::int64_t id) const override;
  nlohmann::json kept_ids() const override;

  struct Counters {
    std::uint64_t started = 0, done = 0, failed = 0;
    std::uint64_t refused_busy = 0;     // 409: another job was running
    std::uint64_t refused_invalid = 0;  // 400: a field or a file was wrong
  };
  Counters counters() const;
  bool running() const;

  // Reports a stage and the share done (0..1); throws to abandon the job when the server stops.
  using Report = std::function<void(const std::string& stage, double fraction)>;
  // The work of a job, on the worker thread: the result object, or a std::exception whose message
  // is the job's error.
  using Work = std::function<nlohmann::json(const Report&)>;

 private:
  struct Job;
  server::api::ControlAnswer submit(const char* kind, nlohmann::json inputs, Work work);
  server::api::ControlError busy_error() const;  // with mu_ held
  std::optional<server::api::ControlError> refuse_if_busy();  // counted
  server::api::ControlError refused_invalid(server::api::ControlError e);  // counted
  void run();
  nlohmann::json status_json(const Job& j) const;  // with mu_ held

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> jobs_;  // oldest first; at most kKeptJobs + 1 (the running one)
  std::shared_ptr<Job> pending_;           // handed to the worker
  std::int64_t next_id_ = 1;
  bool busy_ = false;                      // a job is queued or running
  std::atomic<bool> stopping_{false};
  Counters counters_;
  std::thread worker_;
};

}  // namespace uwbfuse::imu
