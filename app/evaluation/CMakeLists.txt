tslam_add_module(evaluation
  SOURCES src/evaluation.cpp src/kitti_metric.cpp
  DEPENDS tslam::hal Eigen3::Eigen)
