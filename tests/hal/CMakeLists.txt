tslam_add_test_suite(tslam_hal_tests
  SOURCES
    test_time_and_messages.cpp
    test_scripted_device.cpp
    test_codec_devices.cpp
    test_sim_world.cpp
    test_sim_sensors.cpp
    test_geometry.cpp
  DEPENDS tslam::hal)

tslam_add_benchmark(bench_sim SOURCES bench_sim.cpp DEPENDS tslam::hal)
