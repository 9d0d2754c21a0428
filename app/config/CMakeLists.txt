tslam_add_module(config
  SOURCES
    src/config.cpp
    src/config_backends.cpp
    src/config_estimation.cpp
    src/config_graph.cpp
    src/config_log.cpp
    src/config_pipeline.cpp
    src/config_registration.cpp
    src/config_service.cpp
    src/config_sim.cpp
    src/config_yaml.cpp
  DEPENDS tslam::pipeline tslam::hal
  PRIVATE_DEPENDS yaml-cpp)
