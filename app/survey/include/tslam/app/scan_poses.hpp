#pragma once
// A pose for every scan of a run, not only the keyframes': each scan between
// keyframes is registered against the scan of the keyframe nearest in time,
// from the odometry increment as the guess, and placed on that keyframe's
// optimised pose. A match that fails or disagrees with the odometry leaves the
// scan on the odometry increment (counted).
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "tslam/app/evaluation.hpp"
#include "tslam/hal/messages.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app {

// One scan with the odometry at its time (open chain, any origin).
struct OdometryScan {
  hal::LidarScan scan;  // sensor frame
  Eigen::Isometry3d T_odom_robot = Eigen::Isometry3d::Identity();
};

struct ScanPlacementConfig {
  registration::RegistrationConfig registration;  // sampling, normals, ICP (the run's)
  Eigen::Isometry3d T_robot_sensor = Eigen::Isometry3d::Identity();
  double min_fitness = 0.3;           // below: the match is not used
  double max_disagreement_m = 0.5;    // match vs odometry increment, translation...
  double max_disagreement_deg = 5.0;  // ...and rotation
  double prior_sigma_m = 0.05;        // the odometry guess as the match's prior
  double prior_sigma_deg = 1.0;
};

enum class ScanPlacement { keyframe, matched, odometry };

struct PlacedScan {
  hal::Time stamp{};
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
  ScanPlacement placement = ScanPlacement::keyframe;
};

struct ScanPlacementStats {
  std::size_t keyframes = 0, matched = 0, odometry = 0;
  std::size_t outside = 0;  // before the first or after the last keyframe (placed from the nearest one)
};

// keyframes: optimised poses at stamps that are scans' stamps (a keyframe is
// one of the scans), increasing. scans: increasing stamps. Throws
// std::invalid_argument when there is no keyframe or a keyframe stamp has
// no scan.
std::vector<PlacedScan> placeScans(const std::vector<OdometryScan>& scans, const eval::Trajectory& keyframes,
                                   const ScanPlacementConfig& config, ScanPlacementStats* stats = nullptr);

}  // namespace tslam::app
