# uwbfuse_zones: the zones' pure parts (docs/api.md, "Zones"): geometry and the per tag x zone
# dwell state machine. No I/O, threads, clocks or JSON, like fusion/.
add_library(uwbfuse_zones STATIC zone_geometry.cpp zone_tracker.cpp)
target_include_directories(uwbfuse_zones PUBLIC ${UWBFUSE_SOURCE_DIR})
set_target_properties(uwbfuse_zones PROPERTIES POSITION_INDEPENDENT_CODE ON)
