tslam_add_module(graph DEPENDS Eigen3::Eigen nanoflann::nanoflann)
