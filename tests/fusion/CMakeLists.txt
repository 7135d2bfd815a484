# Unit tests of the pure fusion library: one file per unit of the estimator core.
set(fusion_tests multilateration stats rts_linear
    propagator state_helper range_update zero_velocity filters_consistency)
foreach(name ${fusion_tests})
  add_executable(test_fusion_${name} test_${name}.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
  target_link_libraries(test_fusion_${name} PRIVATE uwbfuse_fusion Catch2::Catch2)
  add_test(NAME fusion.${name} COMMAND test_fusion_${name})
endforeach()

# rewritten on the estimator branch: test_paper_scenario.cpp, test_rts_paper.cpp and
# paper_harness.cpp (with paper_run.h) still use the old TagConfig (ekf, tight_coupling,
# yaw_hypotheses) and EngineCounters::ekf_resets, so they are not built here.
