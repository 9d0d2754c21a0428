foreach(flag LIBUSB LIBGPIOD)
  if(TSLAM_HAVE_${flag})
    set(TSLAM_HAVE_${flag}_BOOL true)
  else()
    set(TSLAM_HAVE_${flag}_BOOL false)
  endif()
endforeach()
configure_file(build_info.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.hpp @ONLY)

add_executable(tunnelslam
  main.cpp
  cli_checks.cpp
  cmd_bench.cpp
  cmd_bench_estimation.cpp
  cmd_bench_monitors.cpp
  vo_record.cpp
  bench_estimation_report.cpp
  cmd_calibrate.cpp
  cmd_bench_calibration.cpp
  cmd_config.cpp
  cmd_sim.cpp
  cmd_export.cpp
  cmd_register.cpp
  cmd_run.cpp
  cmd_eval.cpp
  cmd_graph.cpp
  cmd_log.cpp
  cmd_record.cpp
  cmd_version.cpp)
target_include_directories(tunnelslam PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tunnelslam PRIVATE tslam::app CLI11::CLI11 nlohmann_json::nlohmann_json)
tslam_set_warnings(tunnelslam)
# At build/<preset>/app/tunnelslam, where the Makefile, the scripts and the docs find it.
set_target_properties(tunnelslam PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
install(TARGETS tunnelslam RUNTIME DESTINATION bin)

# The onboard service (docs/deployment.md): a systemd unit with the watchdog.
include(GNUInstallDirs)
set(TSLAM_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "where `cmake --install` puts tunnelslam.service")
configure_file(../systemd/tunnelslam.service.in ${CMAKE_CURRENT_BINARY_DIR}/tunnelslam.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tunnelslam.service DESTINATION ${TSLAM_SYSTEMD_UNIT_DIR})
