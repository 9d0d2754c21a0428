tslam_add_test_suite(tslam_calibration_tests
  SOURCES
    test_hand_eye.cpp
    test_tracker_model.cpp
  DEPENDS tslam::estimation)
