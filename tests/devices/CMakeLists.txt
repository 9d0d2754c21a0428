tslam_add_test_suite(tslam_devices_tests
  SOURCES
    pty_pair.cpp
    test_slcan_encoders.cpp
    test_vlp16_udp.cpp
    test_xsens_imu.cpp
    test_gpio.cpp
    test_usb_monitor.cpp
  DEPENDS tslam::hal)
