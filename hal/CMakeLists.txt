tslam_add_module(hal
  SOURCES
    src/time.cpp
    src/device.cpp
    src/source.cpp
  DEPENDS Eigen3::Eigen Threads::Threads)

# Simulator and device byte codecs (sim/, codec/).

# Field log: MCAP writer/reader, recovery, replay (log/).

# Real device backends (can/, lidar/, serial/, gpio/, usb/, camera/).
