# Unit tests of the pure fusion library: one file per unit of the estimator core, and the
# reference experiment end to end (paper_scenario, rts_paper).
set(fusion_tests multilateration stats rts_linear paper_scenario rts_paper
    propagator state_helper range_update zero_velocity filters_consistency)
foreach(name ${fusion_tests})
  add_executable(test_fusion_${name} test_${name}.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
  target_link_libraries(test_fusion_${name} PRIVATE uwbfuse_fusion Catch2::Catch2)
  add_test(NAME fusion.${name} COMMAND test_fusion_${name})
endforeach()
