# Site scenarios (fusion/sim/site_scenario.h): pure, deterministic for a seed, see docs/simulator.md.
target_sources(uwbfuse_fusion PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/spline_path.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ground_plan.cpp
  ${CMAKE_CURRENT_LIST_DIR}/imu_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/range_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/anchor_range_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ceiling_cart.cpp
  ${CMAKE_CURRENT_LIST_DIR}/drone.cpp
  ${CMAKE_CURRENT_LIST_DIR}/hall.cpp
  ${CMAKE_CURRENT_LIST_DIR}/corridor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/handheld.cpp
  ${CMAKE_CURRENT_LIST_DIR}/site_defaults.cpp
  ${CMAKE_CURRENT_LIST_DIR}/site_scenario.cpp
)
