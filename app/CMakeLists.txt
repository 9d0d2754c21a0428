foreach(flag LIBUSB LIBGPIOD REALSENSE)
  if(TSLAM_HAVE_${flag})
    set(TSLAM_HAVE_${flag}_BOOL true)
  else()
    set(TSLAM_HAVE_${flag}_BOOL false)
  endif()
endforeach()
configure_file(src/build_info.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.hpp @ONLY)

# Library: configuration and the pipeline, everything but main().
tslam_add_module(app
  SOURCES
    src/config.cpp
    src/config_backends.cpp
    src/config_yaml.cpp
    src/door_anchoring.cpp
    src/door_detector.cpp
    src/keyframe_selector.cpp
    src/keyframe_store.cpp
    src/fault_tolerance.cpp
    src/pipeline.cpp
    src/feature_fallback.cpp
    src/loop_closure.cpp
    src/config_pipeline.cpp
    src/config_registration.cpp
    src/survey.cpp
    src/carmen_survey.cpp
    src/continuous_odometry.cpp
    src/trajectory_smoothing.cpp
    src/scan_poses.cpp
    src/sim_files.cpp
    src/scan_to_cloud.cpp
    src/config_sim.cpp
    src/config_estimation.cpp
    src/config_graph.cpp
    src/export/canvas.cpp src/export/csv_table.cpp src/export/detection_table.cpp src/export/export_run.cpp src/export/monitor_check.cpp src/export/plot_parts.cpp src/export/plots.cpp src/export/plots_tunnel.cpp src/export/radiation_map.cpp src/export/reconstruction.cpp src/export/report_html.cpp src/export/run_folder.cpp
    src/evaluation.cpp
    src/map_image.cpp
    src/field_log.cpp
    src/config_log.cpp
    src/config_service.cpp
    src/sd_notify.cpp
    src/self_test.cpp
    src/status_blink.cpp
    src/resume.cpp
    src/service.cpp
  DEPENDS tslam::hal tslam::estimation tslam::registration tslam::graph tslam::opencv
  PRIVATE_DEPENDS yaml-cpp nlohmann_json::nlohmann_json)

add_executable(tunnelslam
  src/main.cpp
  src/cli_checks.cpp
  src/cmd_bench.cpp
  src/cmd_bench_estimation.cpp
  src/cmd_bench_monitors.cpp
  src/cmd_calibrate.cpp
  src/cmd_config.cpp
  src/cmd_sim.cpp
  src/cmd_export.cpp
  src/cmd_register.cpp
  src/cmd_run.cpp
  src/cmd_eval.cpp
  src/cmd_graph.cpp
  src/cmd_log.cpp
  src/cmd_version.cpp)
target_include_directories(tunnelslam PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated src)
target_link_libraries(tunnelslam PRIVATE tslam::app CLI11::CLI11 nlohmann_json::nlohmann_json)
tslam_set_warnings(tunnelslam)
install(TARGETS tunnelslam RUNTIME DESTINATION bin)

# The onboard service (docs/deployment.md): a systemd unit with the watchdog.
include(GNUInstallDirs)
set(TSLAM_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "where `cmake --install` puts tunnelslam.service")
configure_file(systemd/tunnelslam.service.in ${CMAKE_CURRENT_BINARY_DIR}/tunnelslam.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tunnelslam.service DESTINATION ${TSLAM_SYSTEMD_UNIT_DIR})
