tslam_add_test_suite(tslam_export_tests
  SOURCES
    export_test_util.cpp
    test_radiation_map.cpp
    test_monitor_check.cpp
    test_detection_table.cpp
    test_export_files.cpp
    test_report_chromium.cpp
  DEPENDS tslam::app tslam::hal tslam::registration)
add_dependencies(tslam_export_tests tunnelslam)
