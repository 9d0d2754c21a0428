tslam_add_test_suite(tslam_kitti_tests
  SOURCES test_kitti.cpp
  DEPENDS tslam::app)
add_dependencies(tslam_kitti_tests tunnelslam)

# A whole survey: not run under the cross build's emulator (make cross-ci).
tslam_add_test_suite(tslam_kitti_survey_tests
  SOURCES test_kitti_survey.cpp
  DEPENDS tslam::app)
add_dependencies(tslam_kitti_survey_tests tunnelslam)
