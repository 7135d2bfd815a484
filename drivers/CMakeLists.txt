# Devices -> Measurements: parsers, encoders and the device-level simulator, time alignment, and
# the JSONL recording format.
add_library(uwbfuse_drivers STATIC
  parsers/trek1000_parser.cpp
  parsers/sc_ahrs_parser.cpp
  parsers/sc_ahrs_commands.cpp
  parsers/dwm1001_parser.cpp
  parsers/dwm1001_commands.cpp
  parsers/witmotion_parser.cpp
  parsers/raw_twr_parser.cpp
  parsers/parser_registry.cpp
  sim/trek1000_encoder.cpp
  sim/sc_ahrs_encoder.cpp
  sim/paper_devices.cpp
  time/clock_aligner.cpp
  recording/jsonl_reader.cpp
  recording/jsonl_writer.cpp
  transport/transport_spec.cpp
  transport/serial_transport.cpp
  transport/serial_ports.cpp
  transport/tcp_transport.cpp
  transport/mqtt_transport.cpp
  transport/file_transport.cpp
  transport/stdin_transport.cpp
)
target_include_directories(uwbfuse_drivers PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_drivers PRIVATE FastFloat::fast_float)
target_link_libraries(uwbfuse_drivers PUBLIC uwbfuse_fusion Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::SERIALPORT PkgConfig::MOSQUITTO)
