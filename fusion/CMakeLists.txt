# Pure math: no I/O, threads, clocks or JSON (see docs/fusion.md).
add_library(uwbfuse_fusion STATIC
  multilateration/linear_ls.cpp
  multilateration/gauss_newton.cpp
  multilateration/dop.cpp
  multilateration/solver.cpp
  multilateration/anchor_geometry.cpp
  multilateration/robust_solver.cpp
  state/propagator.cpp
  filter/range_track.cpp
  filter/imu_filter.cpp
  engine/heading_bank.cpp
  engine/range_cycle.cpp
  engine/track_starter.cpp
  engine/tag_engine.cpp
  stats/error_stats.cpp
  survey/moved_anchor_monitor.cpp
  sim/trajectory.cpp
  sim/paper_scenario.cpp
  smoother/tag_smoother.cpp
  survey/pair_statistics.cpp
  survey/anchor_survey.cpp
  survey/antenna_delay.cpp
  survey/survey_collector.cpp
  survey/frame_fit.cpp
  survey/reference_stops.cpp
)
target_include_directories(uwbfuse_fusion PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_fusion PUBLIC Eigen3::Eigen)
# The filter's hot functions start on a cache line wherever the linker puts them: with GCC's
# default 16-byte alignment the speed of the same object code (the covariance step) depends on
# what else is linked in, which makes benchmarks of unrelated changes move.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(uwbfuse_fusion PRIVATE -falign-functions=64)
endif()
set_target_properties(uwbfuse_fusion PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Modules written as separate pieces of work list their own sources (fusion/<module>/sources.cmake).
foreach(module calibration allan twr sim)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${module}/sources.cmake OPTIONAL)
endforeach()
