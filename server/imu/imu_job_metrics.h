#pragma once
// The IMU jobs' counters (/metrics uwbfuse_imu_jobs_total, uwbfuse_imu_job_running).
#include "server/imu/imu_jobs.h"
#include "server/obs/metric.h"

namespace uwbfuse::imu {

void collect_imu_jobs(const ImuJobs& jobs, obs::Samples& s);

}  // namespace uwbfuse::imu
