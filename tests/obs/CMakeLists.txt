# server/obs: the registry's checks and its two renderings (Prometheus text, /health numbers).
add_executable(test_obs registry_test.cpp $<TARGET_OBJECTS:uwbfuse_catch_main>)
target_link_libraries(test_obs PRIVATE uwbfuse_obs Catch2::Catch2)
add_test(NAME obs.registry COMMAND test_obs)
