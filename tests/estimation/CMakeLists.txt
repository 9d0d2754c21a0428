tslam_add_test_suite(tslam_estimation_tests
  SOURCES
    test_kinematics.cpp
    test_ekf.cpp
    test_odometry_pose.cpp
    test_visual_odometry.cpp
  DEPENDS tslam::estimation tslam::opencv)
