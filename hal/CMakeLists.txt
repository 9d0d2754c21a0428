tslam_add_module(hal
  SOURCES
    src/time.cpp
    src/device.cpp
  DEPENDS Eigen3::Eigen Threads::Threads)
