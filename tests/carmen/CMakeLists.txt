tslam_add_test_suite(tslam_carmen_tests
  SOURCES
    test_carmen_log.cpp
    test_carmen_source.cpp
  DEPENDS tslam::hal BZip2::BZip2)
