# Server tests. Store and REST handler tests (store_*.cpp, api_*.cpp) build into one binary and are
# registered per area by Catch2 tag; the network layer's tests live in http_tests.cmake (its owner's).
if(TARGET uwbfuse_api AND TARGET uwbfuse_pipeline)
  add_executable(test_server_data
    store_migrations_test.cpp
    store_writer_test.cpp
    store_queries_test.cpp
    store_csv_test.cpp
    store_csv_export_test.cpp
    store_shortest_double_test.cpp
    store_stats_test.cpp
    api_time_param_test.cpp
    api_rest_test.cpp
    store_admin_test.cpp
    api_crypto_test.cpp
    api_auth_test.cpp
    api_crud_test.cpp
    api_metrics_test.cpp
    api_openapi_test.cpp
    store_retention_test.cpp
    store_full_disk_test.cpp
    store_upgrade_test.cpp
    api_antenna_delays_test.cpp
    api_floorplan_test.cpp
    config_schema_test.cpp
    zones_test.cpp
    store_zones_test.cpp
    store_postgres_test.cpp
    run_controller_test.cpp
    $<TARGET_OBJECTS:uwbfuse_catch_main>)
  # The pipeline for the REST handlers' real SurveyJob (server/pipeline/survey_job.h).
  target_link_libraries(test_server_data PRIVATE uwbfuse_api uwbfuse_pipeline uwbfuse_run_controller uwbfuse_serve_delays uwbfuse_imu
    uwbfuse_openapi_contract Catch2::Catch2)
  target_compile_definitions(test_server_data PRIVATE
    UWBFUSE_TEST_MIGRATIONS_DIR="${UWBFUSE_SOURCE_DIR}/migrations" UWBFUSE_SOURCE_DIR="${UWBFUSE_SOURCE_DIR}")
  foreach(area store.migrations store.writer store.queries store.csv store.export store.stats store.admin
               store.retention store.full store.upgrade
               api.time_param api.rest api.crypto api.auth api.crud api.metrics api.openapi api.delays api.floorplan config.schema
               zones.geometry zones.tracker store.zones api.zones pipeline.run_controller)
    add_test(NAME server.${area} COMMAND test_server_data "[${area}]")
  endforeach()
  # PgStore against SqliteStore on a throw-away PostgreSQL cluster, started and stopped by fixtures.
  set(UWBFUSE_TEST_PG_DIR "${CMAKE_CURRENT_BINARY_DIR}/pg-cluster")
  add_test(NAME server.store.pg_start
    COMMAND python3 ${UWBFUSE_SOURCE_DIR}/tests/integration/pg_cluster.py start ${UWBFUSE_TEST_PG_DIR})
  add_test(NAME server.store.pg_stop
    COMMAND python3 ${UWBFUSE_SOURCE_DIR}/tests/integration/pg_cluster.py stop ${UWBFUSE_TEST_PG_DIR})
  set_tests_properties(server.store.pg_start PROPERTIES FIXTURES_SETUP postgres TIMEOUT 120)
  set_tests_properties(server.store.pg_stop PROPERTIES FIXTURES_CLEANUP postgres)
  add_test(NAME server.store.postgres COMMAND test_server_data "[store.postgres]")
  set_tests_properties(server.store.postgres PROPERTIES FIXTURES_REQUIRED postgres TIMEOUT 180
    ENVIRONMENT "UWBFUSE_TEST_PG_DIR=${UWBFUSE_TEST_PG_DIR}")
endif()

# The per-fix quality end to end: the store, REST, the CSV export, FixFanout and the stream
# through a real HttpServer, so this binary links the network layer and the pipeline too.
if(TARGET uwbfuse_api AND TARGET uwbfuse_http AND TARGET uwbfuse_pipeline)
  add_executable(test_server_quality fix_quality_test.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
  target_link_libraries(test_server_quality PRIVATE uwbfuse_api uwbfuse_run_controller uwbfuse_serve_delays uwbfuse_http uwbfuse_pipeline uwbfuse_imu Catch2::Catch2)
  target_compile_definitions(test_server_quality PRIVATE
    UWBFUSE_TEST_MIGRATIONS_DIR="${UWBFUSE_SOURCE_DIR}/migrations")
  add_test(NAME server.quality COMMAND test_server_quality "[quality]")
  set_tests_properties(server.quality PROPERTIES TIMEOUT 120)  # a hung socket fails, not stalls
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/http_tests.cmake OPTIONAL)
