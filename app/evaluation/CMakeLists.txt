tslam_add_module(evaluation
  SOURCES src/evaluation.cpp
  DEPENDS tslam::hal Eigen3::Eigen)
