# MQTT out: fixes, source health and the instance's status on a broker (docs/mqtt.md).
add_library(uwbfuse_mqtt STATIC mqtt_publisher.cpp)
target_include_directories(uwbfuse_mqtt PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_mqtt PUBLIC uwbfuse_drivers nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::MOSQUITTO)
