#pragma once
// A survey on a ROS 2 bag (`tunnelslam run --bag FILE.mcap`): the bag's
// PointCloud2 (or LaserScan: planar mode, planarDefaults as for a CARMEN
// log), Imu and Odometry topics through the same pipeline as any run. The
// sensors' mounting comes from /tf_static where it connects them to the
// robot's base (the odometry's child frame, else base_link), else from the
// configuration; the site (start pose, doors) from a tslam.site metadata
// record when the bag has one.
#include <filesystem>
#include <functional>
#include <string>

#include "tslam/app/config.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/hal/ros2/bag_source.hpp"

namespace tslam::app {

struct BagRunOptions {
  hal::ros2::BagConfig bag;
  // The run's --config file, laid again over the planar defaults in planar
  // mode (as runCarmenSurvey does).
  std::filesystem::path config_file;
  // T_world_robot at a time, when the bag was made from a survey with ground
  // truth (a simulator recording, in the tests): the run is scored against it.
  std::function<Eigen::Isometry3d(hal::Time)> ground_truth;
};

// `config` with what the bag says of the sensors: planar defaults for a
// LaserScan bag, the lidar and IMU mounting from /tf_static.
Config bagConfig(const Config& config, const hal::ros2::BagLayout& layout, const BagRunOptions& options);

// Runs the survey; `layout_text` (if given) receives what was read and
// skipped, for the CLI to print. Throws hal::ros2::BagError when the bag
// cannot be run on, hal::log::LogError when the file is unreadable; a chunk
// found corrupt during the run ends it and throws LogError after the
// outputs of what came before were written.
SurveySummary runBagSurvey(const Config& config, const std::filesystem::path& bag, const SurveyOptions& options,
                           const BagRunOptions& run = {}, std::string* layout_text = nullptr);

}  // namespace tslam::app
