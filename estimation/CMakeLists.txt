tslam_add_module(estimation
  SOURCES
    src/kinematics.cpp
    src/ekf.cpp
    src/ekf_models.cpp
    src/visual_odometry.cpp
    src/odometry.cpp
    src/odometry_pose.cpp
    src/calibration/hand_eye.cpp
    src/calibration/tracker_model.cpp
  DEPENDS tslam::hal Eigen3::Eigen
  PRIVATE_DEPENDS tslam::opencv)
