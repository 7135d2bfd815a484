# Structured logs with levels (text or JSON lines); used by the network layer and `serve`.
add_library(uwbfuse_log STATIC logger.cpp)
target_include_directories(uwbfuse_log PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_log PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(uwbfuse_log PUBLIC cxx_std_20)
