# Unit and end-to-end tests of the estimator (fusion/multilateration, fusion/engine) against
# independent answers: closed forms and the simulators' known truth.
set(fusion_engine_tests anchor_geometry robust_solver mirror_guard integrity_monitor range_noise_scale tag_engine
  tag_engine_preview anchor_survey antenna_delay moved_anchor_monitor survey_collector frame_fit reference_stops)
foreach(name ${fusion_engine_tests})
  add_executable(test_fusion_engine_${name} test_${name}.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
  target_link_libraries(test_fusion_engine_${name} PRIVATE uwbfuse_fusion Catch2::Catch2)
  add_test(NAME fusion_engine.${name} COMMAND test_fusion_engine_${name})
endforeach()
