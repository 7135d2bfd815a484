# serve's antenna delays (the REST API's AntennaDelayControl over the store and the pipeline): a
# library of its own, so the REST tests run the real one.
add_library(uwbfuse_serve_delays STATIC serve_delays.cpp)
target_include_directories(uwbfuse_serve_delays PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_serve_delays PUBLIC uwbfuse_pipeline uwbfuse_api uwbfuse_log)

add_executable(uwbfuse
  main.cpp
  args.cpp
  serve.cpp
  serve_storage.cpp
  serve_mqtt.cpp
  serve_zones.cpp
  anchor_range_input.cpp
  anchor_monitor_metrics.cpp
  survey_metrics.cpp
  simulate.cpp
  replay.cpp)
target_link_libraries(uwbfuse PRIVATE uwbfuse_pipeline uwbfuse_run_controller uwbfuse_api uwbfuse_http uwbfuse_serve_delays uwbfuse_imu uwbfuse_mqtt)
target_compile_definitions(uwbfuse PRIVATE
  UWBFUSE_VERSION="${PROJECT_VERSION}"
  UWBFUSE_DEFAULT_WEB_ROOT="${UWBFUSE_SOURCE_DIR}/web"
  UWBFUSE_DEFAULT_MIGRATIONS_DIR="${UWBFUSE_SOURCE_DIR}/migrations")

# Subcommands written as separate pieces of work: compiled in once their file exists.
foreach(cmd calibrate_imu allan ports token export_recording survey calibrate_delays)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${cmd}.cpp)
    target_sources(uwbfuse PRIVATE ${cmd}.cpp)
    string(TOUPPER ${cmd} upper)
    target_compile_definitions(uwbfuse PRIVATE UWBFUSE_HAVE_${upper}=1)
  endif()
endforeach()
