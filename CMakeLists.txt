cmake_minimum_required(VERSION 3.25)
project(uwbfuse VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the accuracy and speed numbers in the README are for optimised builds.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(UWBFUSE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(UWBFUSE_TESTS "Build the tests" ON)
option(UWBFUSE_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(UWBFUSE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(dragonbox 1.1 REQUIRED CONFIG)  # libdragonbox-dev: shortest double -> decimal (CSV export)
find_package(FastFloat 3 REQUIRED CONFIG)  # libfast-float-dev: decimal -> double (JSONL recordings)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)

# Where the server finds its static files and SQL migrations when run from the build tree.
set(UWBFUSE_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

if(UWBFUSE_TESTS)
  find_package(Catch2 2.13 REQUIRED)
  enable_testing()
endif()

# Each part is added only once it exists, so parts can be built while others are being written.
foreach(part fusion drivers server)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
if(UWBFUSE_TESTS)
  add_subdirectory(tests)
endif()
if(UWBFUSE_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
