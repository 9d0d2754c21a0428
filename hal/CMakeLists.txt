tslam_add_module(hal
  SOURCES
    src/time.cpp
    src/device.cpp
    src/source.cpp
  DEPENDS Eigen3::Eigen Threads::Threads)
