# Catch2 v2 main, compiled once and shared by every unit-test binary.
add_library(uwbfuse_catch_main OBJECT catch_main.cpp)
target_link_libraries(uwbfuse_catch_main PUBLIC Catch2::Catch2)

# Tests find the shared recordings beside the checkout (../shared/datasets); a test that needs
# them skips with a clear message when they are absent.
set(UWBFUSE_DATASETS_DIR "${UWBFUSE_SOURCE_DIR}/../shared/datasets" CACHE PATH "Shared datasets folder")

foreach(area contracts fusion fusion_engine fusion_calibration fusion_allan fusion_twr fusion_sim drivers obs server transport integration)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# Every parser fuzzed for a bounded time (10 s each) under ASan, LeakSanitizer and UBSan with
# clang's libFuzzer, seeded from the real captures. tests/fuzz/run.sh runs longer campaigns.
find_program(UWBFUSE_CLANGXX clang++)
if(UWBFUSE_CLANGXX)
  add_test(NAME fuzz.parsers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh 10)
  set_tests_properties(fuzz.parsers PROPERTIES TIMEOUT 900
    ENVIRONMENT "FUZZ_DIR=${CMAKE_BINARY_DIR}/fuzz;UWBFUSE_DATASETS_DIR=${UWBFUSE_DATASETS_DIR}")
else()
  message(STATUS "clang++ not found: the parser fuzz test is not registered (apt-get install clang libclang-rt-14-dev)")
endif()
