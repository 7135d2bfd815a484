# uwbfuse_imu: the IMU tools shared by the CLI (`calibrate-imu`, `allan`) and `serve`'s IMU jobs
# (POST /api/v1/imu/...): the rate-file reader, the reports, and the one-thread job runner.
add_library(uwbfuse_imu STATIC
  rate_table.cpp
  allan_report.cpp
  calibration_report.cpp
  imu_jobs.cpp
  imu_job_metrics.cpp)
target_include_directories(uwbfuse_imu PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_imu PUBLIC uwbfuse_fusion nlohmann_json::nlohmann_json Threads::Threads uwbfuse_os uwbfuse_obs)
