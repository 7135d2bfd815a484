# Transports and live sources: unit tests on real parts (pseudo-terminals through the real
# libserialport, loopback TCP, files), and the test-only shim that lets libserialport open a pty.
enable_language(C)
# The top level's -Wnon-virtual-dtor is C++ only: keep it for C++ and off the C shim.
get_directory_property(transport_test_options COMPILE_OPTIONS)
list(TRANSFORM transport_test_options REPLACE "^-Wnon-virtual-dtor$" "$<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor>")
set_directory_properties(PROPERTIES COMPILE_OPTIONS "${transport_test_options}")
add_library(uwbfuse_pty_shim MODULE pty_shim.c)
target_link_libraries(uwbfuse_pty_shim PRIVATE ${CMAKE_DL_LIBS})
# Preloaded ahead of everything: it must not pull in a sanitizer runtime of its own.
target_compile_options(uwbfuse_pty_shim PRIVATE -fno-sanitize=all)
target_link_options(uwbfuse_pty_shim PRIVATE -fno-sanitize=all)

add_executable(uwbfuse_transport_tests
  test_support.cpp
  transport_spec_test.cpp
  serial_pty_test.cpp
  pty_pair.cpp
  tcp_source_test.cpp
  file_source_test.cpp
  measurement_queue_test.cpp
  reorder_buffer_test.cpp
  recent_rise_test.cpp
  live_config_test.cpp
  tag_config_json_test.cpp
  imu_files_test.cpp
  range_input_test.cpp
  fusion_liveness_test.cpp
  antenna_delays_test.cpp
  shard_test.cpp
  tracking_report_test.cpp)
target_link_libraries(uwbfuse_transport_tests PRIVATE uwbfuse_catch_main Catch2::Catch2 uwbfuse_pipeline)
target_compile_definitions(uwbfuse_transport_tests PRIVATE
  UWBFUSE_DATASETS_DIR="${UWBFUSE_DATASETS_DIR}"
  UWBFUSE_PTY_SHIM="$<TARGET_FILE:uwbfuse_pty_shim>")
add_dependencies(uwbfuse_transport_tests uwbfuse_pty_shim)

add_test(NAME transport.unit COMMAND uwbfuse_transport_tests "~[pty]")
add_test(NAME transport.serial_pty COMMAND uwbfuse_transport_tests "[pty]")
set_tests_properties(transport.serial_pty PROPERTIES
  ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:uwbfuse_pty_shim>;ASAN_OPTIONS=verify_asan_link_order=0"
  TIMEOUT 60)
set_tests_properties(transport.unit PROPERTIES TIMEOUT 60)

# `uwbfuse ports` through the real libserialport on a fake /sys/class/tty the test
# builds; the shim redirects libserialport's sysfs lookups there (UWBFUSE_FAKE_SYSFS).
add_library(uwbfuse_sysfs_shim MODULE sysfs_shim.c)
target_link_libraries(uwbfuse_sysfs_shim PRIVATE ${CMAKE_DL_LIBS})
target_compile_options(uwbfuse_sysfs_shim PRIVATE -fno-sanitize=all)
target_link_options(uwbfuse_sysfs_shim PRIVATE -fno-sanitize=all)
add_test(NAME transport.ports
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ports_test.sh $<TARGET_FILE:uwbfuse> $<TARGET_FILE:uwbfuse_sysfs_shim>)
set_tests_properties(transport.ports PROPERTIES TIMEOUT 30)
