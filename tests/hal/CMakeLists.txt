tslam_add_test_suite(tslam_hal_tests
  SOURCES
    test_time_and_messages.cpp
    test_scripted_device.cpp
  DEPENDS tslam::hal)
