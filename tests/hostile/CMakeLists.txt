# Hostile inputs (issue 32): each file in inputs/ is an attack a reader once
# fell to (crash, memory bomb, silent success); each must now give a named
# error. inputs/ is written by make_inputs.py; fuzzer findings join it.
tslam_add_test_suite(tslam_hostile_tests
  SOURCES
    test_hostile_inputs.cpp
    test_hostile_cli.cpp
  DEPENDS tslam::hal tslam::registration tslam::evaluation)
target_compile_definitions(tslam_hostile_tests PRIVATE
  TSLAM_HOSTILE_INPUTS="${CMAKE_CURRENT_SOURCE_DIR}/inputs"
  TSLAM_TUNNELSLAM_EXE="$<TARGET_FILE:tunnelslam>"
  TSLAM_TEST_EMULATOR="${tslam_support_emulator}")
