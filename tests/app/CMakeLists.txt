tslam_add_test_suite(tslam_app_tests
  SOURCES
    test_config.cpp
    test_cli.cpp
    test_cli_register.cpp
    test_door.cpp
    test_keyframes.cpp
    test_fault_tolerance.cpp
    test_survey.cpp
    test_map_consistency.cpp
    test_feature_fallback.cpp
    test_loop_closure.cpp
    test_cli_eval.cpp
    test_cli_log.cpp
    test_cli_carmen.cpp
    test_cli_graph.cpp
    test_cli_calibrate.cpp
    test_cli_bench.cpp
    test_evaluation.cpp
    test_service.cpp
    test_service_run.cpp
    test_site.cpp
  DEPENDS tslam::app)
add_dependencies(tslam_app_tests tunnelslam)
target_link_libraries(tslam_app_tests PRIVATE nlohmann_json::nlohmann_json)
