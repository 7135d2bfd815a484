# The counters and gauges every layer declares once, and their two renderings (/metrics, /health).
add_library(uwbfuse_obs STATIC registry.cpp prometheus_text.cpp health_json.cpp)
target_include_directories(uwbfuse_obs PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_obs PUBLIC nlohmann_json::nlohmann_json)
target_compile_features(uwbfuse_obs PUBLIC cxx_std_20)
