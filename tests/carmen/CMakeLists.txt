tslam_add_test_suite(tslam_carmen_tests
  SOURCES
    test_carmen_log.cpp
    test_carmen_source.cpp
    test_planar_survey.cpp
    test_planar_loops.cpp
  DEPENDS tslam::hal tslam::app BZip2::BZip2)
