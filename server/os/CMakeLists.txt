# Thread names and scheduling roles (Linux); used by the network layer, the pipeline and the store.
add_library(uwbfuse_os STATIC thread_role.cpp)
target_include_directories(uwbfuse_os PUBLIC ${UWBFUSE_SOURCE_DIR})
target_link_libraries(uwbfuse_os PUBLIC Threads::Threads)
target_compile_features(uwbfuse_os PUBLIC cxx_std_20)
