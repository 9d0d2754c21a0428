tslam_add_test_suite(tslam_app_tests
  SOURCES
    test_config.cpp
    test_cli.cpp
    test_cli_register.cpp
    test_door.cpp
    test_keyframes.cpp
    test_survey.cpp
    test_cli_eval.cpp
    test_cli_log.cpp
    test_evaluation.cpp
  DEPENDS tslam::app)
add_dependencies(tslam_app_tests tunnelslam)
