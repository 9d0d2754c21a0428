tslam_add_module(export
  SOURCES
    src/canvas.cpp src/csv_table.cpp src/detection_table.cpp src/export_run.cpp src/map_image.cpp src/monitor_check.cpp
    src/plot_parts.cpp src/plots_tunnel.cpp
    src/plots.cpp src/radiation_map.cpp src/reconstruction.cpp src/report_html.cpp src/run_folder.cpp
  DEPENDS tslam::config tslam::evaluation tslam::registration tslam::opencv
  PRIVATE_DEPENDS nlohmann_json::nlohmann_json)
