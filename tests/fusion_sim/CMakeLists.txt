# Site scenarios (fusion/sim/site_scenario.h): models against their definitions, determinism,
# kinematic consistency, geometry of each site.
foreach(name jet_and_profiles determinism kinematics ranges geometry handheld)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.cpp)
    add_executable(test_fusion_sim_${name} test_${name}.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
    target_link_libraries(test_fusion_sim_${name} PRIVATE uwbfuse_fusion Catch2::Catch2)
    add_test(NAME fusion.sim.${name} COMMAND test_fusion_sim_${name})
  endif()
endforeach()
