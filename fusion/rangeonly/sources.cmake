# Range-only mode of the engine (see docs/fusion.md, "Range-only mode").
target_sources(uwbfuse_fusion PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/range_cycle.cpp
  ${CMAKE_CURRENT_LIST_DIR}/anchor_plane.cpp
  ${CMAKE_CURRENT_LIST_DIR}/range_only_filter.cpp
)
