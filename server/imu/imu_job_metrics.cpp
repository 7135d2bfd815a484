#include "server/imu/imu_job_metrics.h"

#include <utility>

namespace uwbfuse::imu {
namespace {

constexpr obs::Metric kJobs = obs::counter("uwbfuse_imu_jobs_total", "IMU jobs (POST /api/v1/imu/...) by how they ended or were refused");
constexpr obs::Metric kRunning = obs::gauge("uwbfuse_imu_job_running", "1 while an IMU job is queued or running");

}  // namespace

void collect_imu_jobs(const ImuJobs& jobs, obs::Samples& s) {
  const auto c = jobs.counters();
  for (const auto& [outcome, n] : {std::pair{"started", c.started}, {"done", c.done}, {"failed", c.failed},
                                   {"refused_busy", c.refused_busy}, {"refused_invalid", c.refused_invalid}})
    s.add(kJobs, n, {{"outcome", outcome}});
  s.add(kRunning, jobs.running() ? 1.0 : 0.0);
}

}  // namespace uwbfuse::imu
