tslam_add_module(estimation DEPENDS Eigen3::Eigen)
