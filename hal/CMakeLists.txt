# The geometry core (SE(3)/SO(3), rotations, angles): header-only, Eigen only,
# below every module (registration and graph link it without linking hal).
add_library(tslam_geometry INTERFACE)
target_include_directories(tslam_geometry INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/geometry/include)
target_link_libraries(tslam_geometry INTERFACE Eigen3::Eigen)
add_library(tslam::geometry ALIAS tslam_geometry)

tslam_add_module(hal
  SOURCES
    src/time.cpp
    src/device.cpp
    src/source.cpp
  DEPENDS tslam::geometry Eigen3::Eigen Threads::Threads)

# Simulator and device byte codecs (sim/, codec/).
target_sources(tslam_hal PRIVATE
  src/codec/vlp16.cpp
  src/codec/uvc_formats.cpp
  src/codec/wheel_can.cpp
  src/codec/xsens_mt.cpp
  src/sim/reference_line.cpp
  src/sim/world.cpp
  src/sim/world_build.cpp
  src/sim/world_cast.cpp
  src/sim/trajectory.cpp
  src/sim/sensor_models.cpp
  src/sim/simulator.cpp)

# Field log: MCAP writer/reader, recovery, replay (log/).
target_sources(tslam_hal PRIVATE
  src/log/mcap_io.cpp
  src/log/mcap_writer.cpp
  src/log/mcap_reader.cpp
  src/log/message_codec.cpp
  src/log/viewer_channels.cpp
  src/log/recorder.cpp
  src/log/recover.cpp
  src/log/replay_source.cpp
  src/log/log_info.cpp
  src/log/log_export.cpp
  src/log/log_config.cpp)

# ROS 2 bags in MCAP: CDR decoding of the common sensor messages (ros2/).
target_sources(tslam_hal PRIVATE
  src/ros2/cdr.cpp
  src/ros2/ros2_messages.cpp
  src/ros2/ros2_write.cpp
  src/ros2/camera_pairing.cpp
  src/ros2/point_cloud2.cpp
  src/ros2/bag_layout.cpp
  src/ros2/bag_source.cpp)
target_link_libraries(tslam_hal PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 nlohmann_json::nlohmann_json)

# Real device backends (can/, lidar/, serial/, gpio/, usb/, camera/).
target_sources(tslam_hal PRIVATE
  src/devices/unique_fd.cpp
  src/devices/serial_port.cpp
  src/devices/slcan.cpp
  src/devices/socketcan.cpp
  src/devices/can_encoders.cpp
  src/devices/vlp16_udp.cpp
  src/devices/xsens_imu.cpp
  src/devices/gpio.cpp
  src/devices/gpiod_chip.cpp
  src/devices/usb_monitor.cpp
  src/devices/usb_guard.cpp
  src/devices/libusb_enumerator.cpp
  src/devices/tum_rgbd.cpp
  src/devices/v4l2_capture.cpp
  src/devices/frame_pairing.cpp
  src/devices/realsense_uvc.cpp
  src/devices/device_source.cpp
  src/devices/backends.cpp)
target_link_libraries(tslam_hal PRIVATE tslam::opencv)
if(TSLAM_HAVE_LIBUSB)
  target_link_libraries(tslam_hal PRIVATE PkgConfig::LIBUSB)
  set_property(SOURCE src/devices/libusb_enumerator.cpp APPEND PROPERTY COMPILE_DEFINITIONS TSLAM_HAVE_LIBUSB=1)
endif()
if(TSLAM_HAVE_LIBGPIOD)
  target_link_libraries(tslam_hal PRIVATE PkgConfig::LIBGPIOD)
  set_property(SOURCE src/devices/gpiod_chip.cpp APPEND PROPERTY COMPILE_DEFINITIONS TSLAM_HAVE_LIBGPIOD=1)
endif()

# CARMEN log replay (carmen/)
target_sources(tslam_hal PRIVATE
  src/carmen/carmen_log.cpp
  src/carmen/carmen_source.cpp
  src/carmen/line_reader.cpp)
target_link_libraries(tslam_hal PRIVATE BZip2::BZip2)
