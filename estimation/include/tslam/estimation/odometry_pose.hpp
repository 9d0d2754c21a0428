#pragma once
// Odometry poses of a base controller (hal::OdometryPose: CARMEN ODOM, a ROS
// nav_msgs/Odometry) -> pose increments between consecutive messages, with a
// noise that grows with the increment. The EKF uses them differentially
// (mean body twist over the interval), never the integrated pose itself:
// the open-chain pose has drifted by an unknown amount, its increments have not.
#include <optional>
#include <string>

#include "tslam/estimation/ekf.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::estimation {

struct OdometryPoseConfig {
  // Standard deviations of one increment: a floor plus a part proportional
  // to the distance driven and the angle turned in it (wheel slip, radius
  // and track errors; the classic "alpha" parameters of odometry models).
  double translation_sigma_m = 0.002;      // floor, each of x, y
  double translation_sigma_per_m = 0.05;   // per metre driven
  double rotation_sigma_rad = 0.002;       // floor, yaw
  double rotation_sigma_per_rad = 0.05;    // per radian turned
  double rotation_sigma_rad_per_m = 0.01;  // yaw doubt per metre driven
  // A ground robot neither lifts off nor rolls or pitches: the doubt on the
  // increment's z, roll and pitch. A planar log (2D odometry) says exactly 0;
  // small values hold the filter's height and tilt where the odometry puts them.
  double out_of_plane_sigma_m = 0.002;
  double out_of_plane_sigma_rad = 0.002;
  // Gaps longer than this restart the differencing (a lost stream, not an increment).
  double max_interval_s = 1.0;
};

struct OdometryPoseResult {
  std::optional<OdometryIncrement> increment;
  std::string rejection;  // why there is none (empty for the first message)
};

class OdometryPoseDifferencer {
 public:
  explicit OdometryPoseDifferencer(OdometryPoseConfig config = {}) : config_(config) {}
  OdometryPoseResult update(const hal::OdometryPose& pose);
  // The covariance of an increment T_from_to (right perturbation, translation then rotation).
  Matrix6d incrementCovariance(const Eigen::Isometry3d& T_from_to) const;
  const OdometryPoseConfig& config() const noexcept { return config_; }

 private:
  OdometryPoseConfig config_;
  std::optional<hal::OdometryPose> previous_;
};

}  // namespace tslam::estimation
