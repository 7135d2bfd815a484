# uwbfuse_data: the stores (this folder: SQLite; postgres/: PostgreSQL). The REST handlers over
# them are ../api (uwbfuse_api).
find_package(PostgreSQL REQUIRED)
add_library(uwbfuse_data STATIC
  sqlite_db.cpp
  migrations.cpp
  stats_book.cpp
  shortest_double.cpp
  fixes_csv.cpp
  fix_select.cpp
  export_row.cpp
  read_ahead.cpp
  fix_csv_cursor.cpp
  sqlite_store.cpp
  sqlite_store_reads.cpp
  sqlite_store_writer.cpp
  retention.cpp
  sqlite_store_admin.cpp
  sqlite_store_anchors.cpp
  sqlite_store_zones.cpp
  zone_polygon_text.cpp
  zone_events_csv.cpp
  sqlite_store_floorplan.cpp
  store.cpp
  write_queue.cpp
  store_metrics.cpp
  open_store.cpp
  postgres/pg_conn.cpp
  postgres/pg_migrations.cpp
  postgres/pg_fix_csv.cpp
  postgres/pg_store.cpp
  postgres/pg_store_reads.cpp
  postgres/pg_store_writer.cpp
  postgres/pg_store_site.cpp
)
target_include_directories(uwbfuse_data PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_data PUBLIC
  SQLite::SQLite3 PostgreSQL::PostgreSQL nlohmann_json::nlohmann_json Threads::Threads uwbfuse_fusion uwbfuse_os uwbfuse_zones uwbfuse_obs)
target_link_libraries(uwbfuse_data PRIVATE dragonbox::dragonbox)

# Where migrations are read from when StoreOptions::migrations_dir (--migrations) is empty.
set(UWBFUSE_MIGRATIONS_DIR "${UWBFUSE_SOURCE_DIR}/migrations" CACHE PATH "Default SQL migrations folder")
set_source_files_properties(migrations.cpp PROPERTIES
  COMPILE_DEFINITIONS "UWBFUSE_MIGRATIONS_DIR=\"${UWBFUSE_MIGRATIONS_DIR}\"")
set_target_properties(uwbfuse_data PROPERTIES POSITION_INDEPENDENT_CODE ON)
