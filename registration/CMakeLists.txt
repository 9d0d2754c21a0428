tslam_add_module(registration DEPENDS Eigen3::Eigen)
