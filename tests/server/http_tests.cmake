# Tests of the network layer (server/http). Included by tests/server/CMakeLists.txt; every test
# runs a real HttpServer on 127.0.0.1 with an ephemeral port and Beast clients.
add_executable(test_server_http
  ${CMAKE_CURRENT_LIST_DIR}/http_request_target.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_send_queue.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_static.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_rest.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_websocket.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_hub.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_decisions.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_chunked.cpp
)
target_link_libraries(test_server_http PRIVATE uwbfuse_http uwbfuse_catch_main Catch2::Catch2 nlohmann_json::nlohmann_json)
foreach(part target queue static rest websocket hub decisions chunked)
  add_test(NAME server.http.${part} COMMAND test_server_http "[${part}]")
  # A hung socket must fail the run, not stall it.
  set_tests_properties(server.http.${part} PROPERTIES TIMEOUT 120)
endforeach()

# The issue-5 parts: limits, worker pool, subscriptions and keepalive (network layer only) ...
target_sources(test_server_http PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/http_limits.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_workers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_subscribe.cpp
  ${CMAKE_CURRENT_LIST_DIR}/http_batch.cpp
  ${CMAKE_CURRENT_LIST_DIR}/log_logger_test.cpp)
foreach(part limits workers subscribe batch log)
  add_test(NAME server.http.${part} COMMAND test_server_http "[${part}]")
  set_tests_properties(server.http.${part} PROPERTIES TIMEOUT 120)
endforeach()

# ... and with the real REST API over a real SQLite store: WebSocket tokens and Origin, abuse.
# (The pipeline for the fixture's SurveyJob, api_test_util.h.)
if(TARGET uwbfuse_api AND TARGET uwbfuse_pipeline)
  add_executable(test_server_http_api
    ${CMAKE_CURRENT_LIST_DIR}/http_ws_access.cpp
    ${CMAKE_CURRENT_LIST_DIR}/http_abuse.cpp
    ${CMAKE_CURRENT_LIST_DIR}/os_thread_role_test.cpp)
  target_link_libraries(test_server_http_api PRIVATE uwbfuse_http uwbfuse_api uwbfuse_pipeline uwbfuse_run_controller uwbfuse_serve_delays uwbfuse_imu uwbfuse_catch_main Catch2::Catch2
                                                     nlohmann_json::nlohmann_json)
  target_include_directories(test_server_http_api PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_compile_definitions(test_server_http_api PRIVATE
    UWBFUSE_TEST_MIGRATIONS_DIR="${UWBFUSE_SOURCE_DIR}/migrations")
  foreach(part ws_access abuse)
    add_test(NAME server.http.${part} COMMAND test_server_http_api "[${part}]")
    set_tests_properties(server.http.${part} PROPERTIES TIMEOUT 120)
  endforeach()
  add_test(NAME server.os.thread_role COMMAND test_server_http_api "[os.thread_role]")
endif()
