# uwbfuse-bench: every benchmark of the project in one binary (bench_registry.h). Add a file here
# and register its benchmarks with uwbfuse::bench::add. Speed targets live here, never in tests.
add_executable(uwbfuse-bench
  bench_main.cpp
  allan_bench.cpp)
target_link_libraries(uwbfuse-bench PRIVATE uwbfuse_fusion)
# Speed benchmarks (docs/benchmarks.md); the replay one runs the CLI's own run_replay.
target_sources(uwbfuse-bench PRIVATE bench_ekf.cpp bench_multilateration.cpp bench_parsers.cpp bench_replay.cpp
  bench_storage.cpp bench_ingest.cpp bench_zones.cpp
  ${UWBFUSE_SOURCE_DIR}/server/cli/replay.cpp ${UWBFUSE_SOURCE_DIR}/server/cli/args.cpp)
target_link_libraries(uwbfuse-bench PRIVATE uwbfuse_pipeline uwbfuse_api)
target_include_directories(uwbfuse-bench PRIVATE ${UWBFUSE_SOURCE_DIR})

# uwbfuse-load: the load test against the real `uwbfuse serve` (not in ctest; docs/benchmarks.md).
# It talks through the integration tests' client, which comes with the tests (UWBFUSE_TESTS).
if(TARGET uwbfuse_openapi_contract)
  add_executable(uwbfuse-load load_test.cpp
    ${UWBFUSE_SOURCE_DIR}/tests/integration/server_process.cpp ${UWBFUSE_SOURCE_DIR}/tests/integration/loopback_client.cpp)
  target_link_libraries(uwbfuse-load PRIVATE uwbfuse_openapi_contract Boost::system nlohmann_json::nlohmann_json SQLite::SQLite3 Threads::Threads)
  target_include_directories(uwbfuse-load PRIVATE ${UWBFUSE_SOURCE_DIR})
  target_compile_definitions(uwbfuse-load PRIVATE UWBFUSE_BIN="$<TARGET_FILE:uwbfuse>")
  add_dependencies(uwbfuse-load uwbfuse)
endif()

# uwbfuse-mqtt-load: the capacity benchmark's gateway and fix consumer on a broker
# (bench/mqtt_capacity.py runs it against Mosquitto, shards and a store; docs/benchmarks.md).
add_executable(uwbfuse-mqtt-load mqtt_load.cpp)
target_link_libraries(uwbfuse-mqtt-load PRIVATE nlohmann_json::nlohmann_json Threads::Threads PkgConfig::MOSQUITTO)
target_include_directories(uwbfuse-mqtt-load PRIVATE ${UWBFUSE_SOURCE_DIR})
