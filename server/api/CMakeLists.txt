# uwbfuse_api: the REST handlers (request -> response, over the Store interface), the tokens, the
# metrics text and the wire formats the API owns (the JSON of a fix and of a zone event, also what
# the WebSocket stream sends). It depends on the stores (../store); the stores never on it.
add_library(uwbfuse_api STATIC
  crypto.cpp
  api_tokens.cpp
  time_param.cpp
  fix_json.cpp
  zone_event_json.cpp
  fix_params.cpp
  rest_api.cpp
  rest_points_runs.cpp
  rest_survey.cpp
  rest_antenna_delays.cpp
  rest_imu.cpp
  rest_zones.cpp
  rest_floorplan.cpp
  image_sniff.cpp
  rest_metrics.cpp
  storage_health.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp
)
target_include_directories(uwbfuse_api PUBLIC ${UWBFUSE_SOURCE_DIR})
find_package(OpenSSL REQUIRED)  # libcrypto: SHA-256, random bytes, constant-time compare (crypto.h)
target_link_libraries(uwbfuse_api PUBLIC uwbfuse_data uwbfuse_obs nlohmann_json::nlohmann_json Threads::Threads)
target_link_libraries(uwbfuse_api PRIVATE OpenSSL::Crypto)
set_target_properties(uwbfuse_api PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The OpenAPI document is a static file, embedded as a string at build time (re-run on change).
set(UWBFUSE_OPENAPI_JSON "${CMAKE_CURRENT_SOURCE_DIR}/openapi.json")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${UWBFUSE_OPENAPI_JSON}")
file(READ "${UWBFUSE_OPENAPI_JSON}" OPENAPI_JSON)
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/openapi_document.cpp.in"
               "${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp" @ONLY)
