# The API's documents as contracts on real answers, for the unit and the integration tests.
find_path(VALIJSON_INCLUDE_DIR valijson/validator.hpp REQUIRED)
add_library(uwbfuse_openapi_contract STATIC openapi_contract.cpp)
target_include_directories(uwbfuse_openapi_contract PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} SYSTEM PRIVATE ${VALIJSON_INCLUDE_DIR})
target_link_libraries(uwbfuse_openapi_contract PUBLIC nlohmann_json::nlohmann_json)
target_compile_definitions(uwbfuse_openapi_contract PRIVATE
  UWBFUSE_OPENAPI_JSON="${UWBFUSE_SOURCE_DIR}/server/api/openapi.json")
