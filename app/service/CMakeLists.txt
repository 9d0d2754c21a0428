tslam_add_module(service
  SOURCES src/service.cpp src/sd_notify.cpp src/self_test.cpp src/status_blink.cpp
  DEPENDS tslam::config tslam::hal
  PRIVATE_DEPENDS nlohmann_json::nlohmann_json)
