# uwbfuse_data: the stores (this folder: SQLite; postgres/: PostgreSQL) and the REST handlers over
# them (../api).
find_package(PostgreSQL REQUIRED)
add_library(uwbfuse_data STATIC
  sqlite_db.cpp
  migrations.cpp
  stats_book.cpp
  shortest_double.cpp
  fixes_csv.cpp
  fix_json.cpp
  fix_select.cpp
  export_row.cpp
  read_ahead.cpp
  fix_csv_cursor.cpp
  sqlite_store.cpp
  retention.cpp
  sqlite_store_admin.cpp
  sqlite_store_anchors.cpp
  sqlite_store_zones.cpp
  zone_event_json.cpp
  sqlite_store_floorplan.cpp
  store.cpp
  write_queue.cpp
  store_metrics.cpp
  open_store.cpp
  postgres/pg_conn.cpp
  postgres/pg_migrations.cpp
  postgres/pg_fix_csv.cpp
  postgres/pg_store.cpp
  postgres/pg_store_site.cpp
  ../api/sha256.cpp
  ../api/api_tokens.cpp
  ../api/time_param.cpp
  ../api/fix_params.cpp
  ../api/rest_api.cpp
  ../api/rest_points_runs.cpp
  ../api/rest_survey.cpp
  ../api/rest_antenna_delays.cpp
  ../api/rest_imu.cpp
  ../api/rest_zones.cpp
  ../api/rest_floorplan.cpp
  ../api/image_sniff.cpp
  ../api/rest_metrics.cpp
  ../api/storage_health.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp
)
target_include_directories(uwbfuse_data PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_data PUBLIC
  SQLite::SQLite3 PostgreSQL::PostgreSQL nlohmann_json::nlohmann_json Threads::Threads uwbfuse_fusion uwbfuse_os uwbfuse_zones uwbfuse_obs)
target_link_libraries(uwbfuse_data PRIVATE dragonbox::dragonbox)

# The OpenAPI document is a static file, embedded as a string at build time (re-run on change).
set(UWBFUSE_OPENAPI_JSON "${UWBFUSE_SOURCE_DIR}/server/api/openapi.json")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${UWBFUSE_OPENAPI_JSON}")
file(READ "${UWBFUSE_OPENAPI_JSON}" OPENAPI_JSON)
configure_file("${UWBFUSE_SOURCE_DIR}/server/api/openapi_document.cpp.in"
               "${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp" @ONLY)

# Where migrations are read from when StoreOptions::migrations_dir (--migrations) is empty.
set(UWBFUSE_MIGRATIONS_DIR "${UWBFUSE_SOURCE_DIR}/migrations" CACHE PATH "Default SQL migrations folder")
set_source_files_properties(migrations.cpp PROPERTIES
  COMPILE_DEFINITIONS "UWBFUSE_MIGRATIONS_DIR=\"${UWBFUSE_MIGRATIONS_DIR}\"")
set_target_properties(uwbfuse_data PROPERTIES POSITION_INDEPENDENT_CODE ON)
