tslam_add_module(registration
  SOURCES
    src/cloud_io.cpp
    src/filters.cpp
    src/icp.cpp
    src/io_common.cpp
    src/kdtree.cpp
    src/kitti_io.cpp
    src/pcd_io.cpp
    src/ply_io.cpp
    src/point_cloud.cpp
    src/prepared_cloud.cpp
    src/registration_config.cpp
    src/se3.cpp
    src/synthetic.cpp
  DEPENDS Eigen3::Eigen nanoflann::nanoflann)
