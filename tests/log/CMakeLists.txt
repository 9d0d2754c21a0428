tslam_add_test_suite(tslam_log_tests
  SOURCES
    test_mcap.cpp
    test_recover.cpp
    test_recorder.cpp
    test_mcap_js.cpp
    test_replay_sim.cpp
  DEPENDS tslam::hal nlohmann_json::nlohmann_json)
# The independent reader check installs @mcap/core and @mcap/support here.
target_compile_definitions(tslam_log_tests PRIVATE
  TSLAM_LOG_NPM_DIR="${CMAKE_CURRENT_BINARY_DIR}/npm"
  TSLAM_LOG_CHECK_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/check_mcap.mjs")

tslam_add_benchmark(bench_log SOURCES bench_log.cpp DEPENDS tslam::hal)
