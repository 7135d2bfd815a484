add_library(uwbfuse_pipeline STATIC
  fusion_liveness.cpp
  fusion_stage.cpp
  reference_tracker.cpp
  fix_fanout.cpp
  kit_decoder.cpp
  run_core.cpp
  sim_run.cpp
  measurement_queue.cpp
  reorder_buffer.cpp
  live_config.cpp
  shard.cpp
  tag_settings.cpp
  tag_config_json.cpp
  storage_config.cpp
  http_config.cpp
  source_device.cpp
  live_source.cpp
  live_run.cpp
  smoothed_fix_writer.cpp
  imu_files.cpp
  anchor_monitor_config.cpp
  anchor_monitor_report.cpp
  tracking_report.cpp
  engine_metrics.cpp
  source_metrics.cpp
  antenna_delays.cpp
  delay_report.cpp
  survey_report.cpp
  survey_job.cpp
  tag_delay_job.cpp
  zone_detector.cpp)
target_include_directories(uwbfuse_pipeline PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_pipeline PUBLIC uwbfuse_drivers uwbfuse_fusion nlohmann_json::nlohmann_json Threads::Threads uwbfuse_os uwbfuse_zones uwbfuse_obs uwbfuse_log)

# The run owner (RunController): the REST API's RunControl (server/api/run_control.h) over the
# store and the running Run, a library of its own so the REST tests run the real one.
add_library(uwbfuse_run_controller STATIC run_controller.cpp)
target_link_libraries(uwbfuse_run_controller PUBLIC uwbfuse_pipeline uwbfuse_api)
