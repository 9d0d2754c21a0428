tslam_add_test_suite(tslam_devices_tests RUN_SERIAL_EMULATED
  SOURCES
    pty_pair.cpp
    test_slcan_encoders.cpp
    test_vlp16_udp.cpp
    test_xsens_imu.cpp
    test_gpio.cpp
    test_usb_monitor.cpp
    test_usb_guard.cpp
    test_tum_rgbd.cpp
    test_uvc_formats.cpp
    test_v4l2_capture.cpp
    test_device_source.cpp
    test_live_transports.cpp
  DEPENDS tslam::hal tslam::opencv)

# The whole pipeline over the real transports (needs the app library), fed at
# real rate: it lost a metre of encoder data beside another survey test at -j2.
tslam_add_test_suite(tslam_devices_survey_tests RUN_SERIAL
  SOURCES
    pty_pair.cpp
    test_survey_live.cpp
    test_cli_live.cpp
  DEPENDS tslam::app)
# test_cli_live.cpp runs `tunnelslam run` on the live transports as a child.
add_dependencies(tslam_devices_survey_tests tunnelslam)
target_link_libraries(tslam_devices_survey_tests PRIVATE nlohmann_json::nlohmann_json)
