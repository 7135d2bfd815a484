# One folder per role; each folder's CMakeLists.txt defines its library.
#   store/  SQLite store, migrations runner, batched writer, queries, stats, CSV  -> uwbfuse_data
#   api/    REST handlers over the store (pure request -> response), wire formats  -> uwbfuse_api
#   http/   Boost.Beast listener, sessions, WebSocket hub                          -> uwbfuse_http
#   pipeline/ sources -> parsers -> time alignment -> engines -> fan-out          -> uwbfuse_pipeline
#   mqtt/   fixes, source health and instance status published on a broker          -> uwbfuse_mqtt
#   log/    structured log lines with levels                                      -> uwbfuse_log
#   obs/    counters and gauges, declared once, rendered as /metrics and /health  -> uwbfuse_obs
#   os/     thread names and scheduling roles                                      -> uwbfuse_os
#   imu/    IMU calibration and Allan reports, the CLI's and serve's IMU jobs       -> uwbfuse_imu
#   zones/  zone geometry and the enter/exit dwell state machine (pure)           -> uwbfuse_zones
#   cli/    the `uwbfuse` binary and its subcommands
foreach(part log obs os zones store api http imu pipeline mqtt cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
