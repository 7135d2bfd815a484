# Unit tests of the pure fusion library.
set(fusion_tests multilateration ekf_jacobians ekf_static ekf_consistency ekf_anchor_bias stats paper_scenario rts_linear rts_paper
    constant_velocity_range_only)
foreach(name ${fusion_tests})
  add_executable(test_fusion_${name} test_${name}.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
  target_link_libraries(test_fusion_${name} PRIVATE uwbfuse_fusion Catch2::Catch2)
  add_test(NAME fusion.${name} COMMAND test_fusion_${name})
endforeach()
