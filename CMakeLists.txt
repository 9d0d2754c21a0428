cmake_minimum_required(VERSION 3.25)
project(tunnelslam VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "Graph SLAM over point-cloud matching for long tunnels")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(TSLAM_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(TSLAM_BUILD_TESTS "Build the Catch2 test suites" ON)
option(TSLAM_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
option(TSLAM_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset)" OFF)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/toolchains/cmake")
include(TslamTargets)
include(TslamDependencies)

add_subdirectory(hal)
add_subdirectory(estimation)
add_subdirectory(registration)
add_subdirectory(graph)
add_subdirectory(app)

if(TSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
