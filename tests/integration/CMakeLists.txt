add_executable(uwbfuse_integration_tests serve_test.cpp fix_csv.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_integration_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json SQLite::SQLite3 Threads::Threads)
target_compile_definitions(uwbfuse_integration_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_integration_tests uwbfuse)
add_test(NAME integration.serve COMMAND uwbfuse_integration_tests)
set_tests_properties(integration.serve PROPERTIES TIMEOUT 300)

# Zones: zone enter/exit events of the simulated tag through a real serve.
add_executable(uwbfuse_zones_tests serve_zones_test.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_zones_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_zones_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_zones_tests uwbfuse)
add_test(NAME integration.zones COMMAND uwbfuse_zones_tests)
set_tests_properties(integration.zones PROPERTIES TIMEOUT 120)

# The reference experiment's acceptance check: simulate -> replay -> the project's scorer, over the stops.
add_test(NAME integration.paper_accuracy
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paper_accuracy.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.paper_accuracy PROPERTIES TIMEOUT 300)
set_tests_properties(integration.paper_accuracy PROPERTIES SKIP_RETURN_CODE 77)

# Live sources: serve --config with a UWB source over TCP and an IMU source from a file,
# fed the simulated kit's device bytes; the gateway drops and returns.
add_executable(uwbfuse_sources_tests sources_test.cpp live_changes_test.cpp serve_runs_test.cpp serve_config_test.cpp serve_antenna_delays_test.cpp
  kit_streams.cpp live_probe.cpp
  server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_sources_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2 uwbfuse_drivers uwbfuse_fusion
  Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_sources_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>"
  UWBFUSE_SOURCE_DIR="${UWBFUSE_SOURCE_DIR}")
add_dependencies(uwbfuse_sources_tests uwbfuse)
add_test(NAME integration.sources COMMAND uwbfuse_sources_tests "~[estimator]~[delays]~[runs]")
set_tests_properties(integration.sources PROPERTIES TIMEOUT 120)
# The run owner through a real serve: REST run start and stop, arrivals scored in /stats, a serve
# that cannot bind its port leaving the runs as they were.
add_test(NAME integration.serve_runs COMMAND uwbfuse_sources_tests "[runs]")
set_tests_properties(integration.serve_runs PROPERTIES TIMEOUT 300)
# The antenna delays through a real serve (REST, applied live, restart).
add_test(NAME integration.antenna_delays COMMAND uwbfuse_sources_tests "[delays]")
set_tests_properties(integration.antenna_delays PROPERTIES TIMEOUT 120)
# The effective estimator configuration (site mirror policy, per-tag settings) stored with the run.
add_test(NAME integration.serve_config COMMAND uwbfuse_sources_tests "[estimator]")
set_tests_properties(integration.serve_config PROPERTIES TIMEOUT 120)

# `replay --smooth`: simulate -> replay forward and smoothed -> the project's scorer.
add_test(NAME integration.replay_smooth
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_smooth.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.replay_smooth PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
# The real-data accuracy target: the Hanyang dynamic recording, converted, replayed (range-only) and
# scored in 2D against RTK-GNSS; 2D RMSE <= 0.5 m. Skips (77) without ../shared.
add_test(NAME integration.hanyang_accuracy
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hanyang_accuracy.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.hanyang_accuracy PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)

# Accuracy and uncertainty coverage on 3D sites (synthetic-3d and the site scenarios),
# replayed with the defaults and scored by the project's judge. Skips (77) without ../shared.
add_test(NAME integration.site_accuracy
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/site_accuracy.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.site_accuracy PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# The replay engine flags (--zupt, --imu, --tag-height, ...): usage errors and effects.
add_test(NAME integration.replay_flags
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_flags.sh $<TARGET_FILE:uwbfuse>)
set_tests_properties(integration.replay_flags PROPERTIES TIMEOUT 120)

# Network limits and logs: serve with small --max-* / --rate-* flags and --log-format json.
add_executable(uwbfuse_serve_limits_tests serve_limits_test.cpp server_process.cpp)
target_link_libraries(uwbfuse_serve_limits_tests PRIVATE uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_serve_limits_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_serve_limits_tests uwbfuse)
add_test(NAME integration.serve_limits COMMAND uwbfuse_serve_limits_tests)
set_tests_properties(integration.serve_limits PROPERTIES TIMEOUT 120)

# Crash safety: SIGKILL during heavy ingest, restart, integrity_check, loss <= one batch.
add_executable(uwbfuse_crash_tests crash_test.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_crash_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json SQLite::SQLite3 Threads::Threads)
target_compile_definitions(uwbfuse_crash_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_crash_tests uwbfuse)
add_test(NAME integration.crash COMMAND uwbfuse_crash_tests)
set_tests_properties(integration.crash PROPERTIES TIMEOUT 120)

# Each transport: serve --config with both devices on serial ports (pseudo-terminals
# opened through the real libserialport; the server process gets the test-only pty shim
# preloaded), unplugged and replugged; and the anchor's bytes on the server's stdin.
add_executable(uwbfuse_serve_transport_tests serve_serial_test.cpp serve_stdin_test.cpp serve_rx_power_test.cpp kit_streams.cpp live_probe.cpp fix_csv.cpp
  server_process.cpp loopback_client.cpp ../transport/pty_pair.cpp ../transport/test_support.cpp)
target_include_directories(uwbfuse_serve_transport_tests PRIVATE ../transport)
target_link_libraries(uwbfuse_serve_transport_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2 uwbfuse_pipeline
  Boost::system nlohmann_json::nlohmann_json SQLite::SQLite3 Threads::Threads)
target_compile_definitions(uwbfuse_serve_transport_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>"
  UWBFUSE_PTY_SHIM="$<TARGET_FILE:uwbfuse_pty_shim>" UWBFUSE_DATASETS_DIR="${UWBFUSE_DATASETS_DIR}")
add_dependencies(uwbfuse_serve_transport_tests uwbfuse uwbfuse_pty_shim)
add_test(NAME integration.serve_serial COMMAND uwbfuse_serve_transport_tests "[serial]")
add_test(NAME integration.serve_stdin COMMAND uwbfuse_serve_transport_tests "[stdin]")
# The DW1000 receive powers (raw-twr rxdiag) from a file source through storage, export and replay.
add_test(NAME integration.serve_rx_power COMMAND uwbfuse_serve_transport_tests "[rxpower]")
set_tests_properties(integration.serve_serial integration.serve_stdin integration.serve_rx_power PROPERTIES TIMEOUT 60)
# TLS: serve --tls-cert/--tls-key with a certificate the openssl tool makes at test time.
add_executable(uwbfuse_serve_tls_tests serve_tls_test.cpp server_process.cpp loopback_client.cpp)
find_package(OpenSSL REQUIRED)
target_link_libraries(uwbfuse_serve_tls_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json OpenSSL::SSL OpenSSL::Crypto Threads::Threads)
target_compile_definitions(uwbfuse_serve_tls_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_serve_tls_tests uwbfuse)
add_test(NAME integration.serve_tls COMMAND uwbfuse_serve_tls_tests)
set_tests_properties(integration.serve_tls PROPERTIES TIMEOUT 120)

# The site scenarios (docs/simulator.md): each written by `simulate`, well formed, replayable,
# deterministic for a seed; the simulate flags and usage errors.
add_test(NAME integration.simulate_sites
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/simulate_sites.sh $<TARGET_FILE:uwbfuse>)
set_tests_properties(integration.simulate_sites PROPERTIES TIMEOUT 300)

# `uwbfuse COMMAND --help` for every command: its own usage and options only.
add_test(NAME integration.cli_help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_help.sh $<TARGET_FILE:uwbfuse>)
set_tests_properties(integration.cli_help PROPERTIES TIMEOUT 60)

# Anchor self-survey: `uwbfuse survey` on the simulator's sites and constructed inputs
# (verdicts, bad lines, bad options, progress); on the shared recordings (synthetic-3d scored
# against their anchors, the TREK1000 capture; skips (77) without ../shared); and its output
# loaded by a real `serve --config` on loopback.
add_test(NAME integration.survey_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/survey_cli.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.survey_cli PROPERTIES TIMEOUT 180)
add_test(NAME integration.survey_sites
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/survey_sites.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.survey_sites PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
add_executable(uwbfuse_survey_tests survey_serve_test.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_survey_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_survey_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_survey_tests uwbfuse)
add_test(NAME integration.survey_serve COMMAND uwbfuse_survey_tests)
set_tests_properties(integration.survey_serve PROPERTIES TIMEOUT 120)
# The moved-anchor alarm: serve --config on a ceiling-cart recording whose anchor A1 is
# moved at t = 60 s, and on the clean one; health and /metrics over loopback.
add_executable(uwbfuse_moved_anchor_tests serve_moved_anchor_test.cpp live_probe.cpp fix_csv.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_moved_anchor_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_moved_anchor_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_moved_anchor_tests uwbfuse)
add_test(NAME integration.moved_anchor COMMAND uwbfuse_moved_anchor_tests)
set_tests_properties(integration.moved_anchor PROPERTIES TIMEOUT 180)

# Storage faults against a real serve: a real full file system (a small tmpfs: the run's end,
# SIGTERM and a restart on it, writing resuming when space returns; skipped where a tmpfs cannot be
# mounted), and the database file deleted while serving.
add_test(NAME integration.full_disk
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/storage_faults.py full-disk $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.full_disk PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)
add_test(NAME integration.db_deleted
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/storage_faults.py deleted $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.db_deleted PROPERTIES TIMEOUT 120)

# The live anchor survey: POST /api/v1/survey on a serve fed a ceiling-cart recording
# with its anchors configured displaced; apply, versions, restore; the simulator's verdict.
add_executable(uwbfuse_live_survey_tests serve_live_survey_test.cpp live_probe.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_live_survey_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_live_survey_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_live_survey_tests uwbfuse)
add_test(NAME integration.live_survey COMMAND uwbfuse_live_survey_tests)
set_tests_properties(integration.live_survey PROPERTIES TIMEOUT 180)

add_test(NAME integration.calibrate_delays_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_delays_cli.sh $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.calibrate_delays_cli PROPERTIES TIMEOUT 120)

# Prometheus' own linter (`promtool check metrics`, Debian's prometheus package,
# installed by tools/setup.sh for the test command) on a live /metrics of a serve making fixes, and
# a few families' values. A missing promtool fails the test, it does not skip.
add_test(NAME integration.metrics_promtool
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/metrics_promtool.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.metrics_promtool PROPERTIES TIMEOUT 120)
# /metrics and /health agree on every number they share (one registry, server/obs).
add_test(NAME integration.metrics_health_agree
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/metrics_health_agree.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.metrics_health_agree PROPERTIES TIMEOUT 300)

# The CSV export read by Python's csv module (DictReader) against the paged JSON
# /api/v1/fixes for the same selections of a finished simulated run (standard library only).
add_test(NAME integration.fixes_csv_python
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/fixes_csv_python.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.fixes_csv_python PROPERTIES TIMEOUT 120)

# The IMU tools as server jobs (POST /api/v1/imu/calibration and /allan, GET
# /api/v1/imu/jobs/{id}) on recordings generated with known truth (no ../shared needed).
add_executable(uwbfuse_imu_jobs_tests serve_imu_jobs_test.cpp live_probe.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_imu_jobs_tests PRIVATE uwbfuse_openapi_contract uwbfuse_calibration_sim uwbfuse_catch_main
  Catch2::Catch2 Boost::system nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(uwbfuse_imu_jobs_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_imu_jobs_tests uwbfuse)
add_test(NAME integration.serve_imu_jobs COMMAND uwbfuse_imu_jobs_tests)
set_tests_properties(integration.serve_imu_jobs PROPERTIES TIMEOUT 240)

# serve with an MQTT source and publisher against a real Mosquitto
# (started by the test on a free loopback port): two tags in and out, retained statuses, an
# oversized payload, the broker restarted, serve killed (its last will).
add_test(NAME integration.mqtt
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_serve.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.mqtt PROPERTIES TIMEOUT 180)

# Two `serve --shard K/2` instances on one MQTT topic of six tags: each tag
# fused by the instance FNV-1a-32 names, every fix on MQTT, counts and RMSE equal to a replay.
add_test(NAME integration.mqtt_shards
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_shards.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.mqtt_shards PROPERTIES TIMEOUT 180)
# On a throw-away PostgreSQL 15 cluster each (pg_cluster.py: initdb,
# pg_ctl on a free loopback port, as the postgres user under root): serve --db postgresql://...
# (REST, CSV, the database restarted under it, an instance killed and restarted), and the two
# shards above sharing one database.
add_test(NAME integration.postgres
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/pg_serve.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.postgres PROPERTIES TIMEOUT 180)
# Zone enter/exit events published on uwbfuse/<site>/zones/<zone>/events, equal to the stored ones.
add_test(NAME integration.mqtt_zones
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_zones.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.mqtt_zones PROPERTIES TIMEOUT 180)
add_test(NAME integration.mqtt_shards_postgres
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_shards.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR} --postgres)
set_tests_properties(integration.mqtt_shards_postgres PROPERTIES TIMEOUT 180)
# A JSONL gateway with its own clock (1000 s ahead, 5 s behind), IMU lines before the ranges in
# 100 ms messages: the fused fixes equal a replay of the same lines in number and 2D RMSE.
add_test(NAME integration.mqtt_gateway_clock
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_gateway_clock.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.mqtt_gateway_clock PROPERTIES TIMEOUT 180)
add_test(NAME integration.mqtt_provisional
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_provisional.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.mqtt_provisional PROPERTIES TIMEOUT 180)
# Health names a reorder buffer too small for its window, with what to raise.
add_test(NAME integration.overload_health
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/overload_health.py $<TARGET_FILE:uwbfuse> ${UWBFUSE_SOURCE_DIR})
set_tests_properties(integration.overload_health PROPERTIES TIMEOUT 180)
# Floor plans: upload, types and sizes, ETag, placement validation, restart.
add_executable(uwbfuse_floorplan_tests serve_floorplan_test.cpp server_process.cpp loopback_client.cpp)
target_link_libraries(uwbfuse_floorplan_tests PRIVATE uwbfuse_openapi_contract uwbfuse_catch_main Catch2::Catch2
  Boost::system nlohmann_json::nlohmann_json SQLite::SQLite3 Threads::Threads)
target_compile_definitions(uwbfuse_floorplan_tests PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
add_dependencies(uwbfuse_floorplan_tests uwbfuse)
add_test(NAME integration.floorplan_api COMMAND uwbfuse_floorplan_tests)
set_tests_properties(integration.floorplan_api PROPERTIES TIMEOUT 120)
