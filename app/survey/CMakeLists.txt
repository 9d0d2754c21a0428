tslam_add_module(survey
  SOURCES
    src/survey.cpp
    src/carmen_survey.cpp
    src/bag_survey.cpp
    src/kitti_survey.cpp
    src/lidar_odometry.cpp
    src/scan_sequence.cpp
    src/field_log.cpp
    src/log_results.cpp
    src/survey_map.cpp
    src/resume.cpp
    src/scan_poses.cpp
    src/sim_files.cpp
  DEPENDS tslam::config tslam::pipeline tslam::evaluation tslam::hal
  PRIVATE_DEPENDS tslam::export nlohmann_json::nlohmann_json)
