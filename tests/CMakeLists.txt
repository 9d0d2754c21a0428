# One Catch2 executable per module; every TEST_CASE becomes its own CTest
# test. A test that cannot run here (missing data, missing kernel feature)
# prints a line starting with "TSLAM-SKIP:" and CTest reports it skipped.

add_library(tslam_test_support STATIC support/catch_main.cpp support/test_support.cpp support/child_process.cpp)
target_include_directories(tslam_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(tslam_test_support PUBLIC Catch2::Catch2)
# In the cross build the spawned tunnelslam is an aarch64 binary: it runs
# through the emulator (no binfmt_misc here).
string(JOIN " " tslam_support_emulator ${CMAKE_CROSSCOMPILING_EMULATOR})
target_compile_definitions(tslam_test_support PRIVATE
  TSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TSLAM_TUNNELSLAM_EXE="$<TARGET_FILE:tunnelslam>"
  TSLAM_TEST_EMULATOR="${tslam_support_emulator}")

# Under qemu-aarch64 the same test runs 5-50x slower (a survey 20-50x: the
# floating point is emulated): the per-test limit, which overrides ctest
# --timeout, grows.
if(CMAKE_CROSSCOMPILING_EMULATOR)
  set(tslam_test_timeout_s 3600)
else()
  set(tslam_test_timeout_s 300)
endif()

# tslam_add_test_suite(<name> [RUN_SERIAL] [RUN_SERIAL_EMULATED] SOURCES ... DEPENDS ...)
# RUN_SERIAL: its tests run alone (ctest -j runs nothing beside them), for
# tests that keep real time and lose data when another test takes the cores.
# RUN_SERIAL_EMULATED: alone only under the emulator, where millisecond
# windows (reorder, reopen) are missed when another test takes a core.
function(tslam_add_test_suite name)
  cmake_parse_arguments(ARG "RUN_SERIAL;RUN_SERIAL_EMULATED" "" "SOURCES;DEPENDS" ${ARGN})
  if(ARG_RUN_SERIAL_EMULATED AND CMAKE_CROSSCOMPILING_EMULATOR)
    set(ARG_RUN_SERIAL TRUE)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE tslam_test_support ${ARG_DEPENDS})
  tslam_set_warnings(${name})
  catch_discover_tests(${name}
    TEST_PREFIX "${name}: "
    PROPERTIES SKIP_REGULAR_EXPRESSION "TSLAM-SKIP:" TIMEOUT ${tslam_test_timeout_s} RUN_SERIAL ${ARG_RUN_SERIAL})
endfunction()

# tslam_add_benchmark(<name> SOURCES ... DEPENDS ...): a Google Benchmark
# executable (not run by CTest); built only when Google Benchmark is found.
function(tslam_add_benchmark name)
  if(NOT TARGET benchmark::benchmark)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARG_DEPENDS})
  target_compile_definitions(${name} PRIVATE TSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  tslam_set_warnings(${name})
endfunction()

# Every folder with a CMakeLists.txt is a suite (hal, log, estimation, ...).
file(GLOB suite_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${suite_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
