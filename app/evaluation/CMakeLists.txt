tslam_add_module(evaluation
  SOURCES src/evaluation.cpp src/edge_consistency.cpp src/kitti_metric.cpp
  DEPENDS tslam::hal tslam::graph Eigen3::Eigen)
