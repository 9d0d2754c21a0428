#include "tslam/app/keyframe_selector.hpp"

#include <cmath>
#include <numbers>

namespace tslam::app {

bool KeyframeSelector::isKeyframe(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot) const {
  if (!last_stamp_) return true;
  const Eigen::Isometry3d T_last_robot = T_odom_last_.inverse() * T_odom_robot;
  const double angle_deg = Eigen::AngleAxisd(T_last_robot.rotation()).angle() * 180.0 / std::numbers::pi;
  const double elapsed_s = hal::toSeconds(stamp - *last_stamp_);
  return T_last_robot.translation().norm() >= config_.distance_m || angle_deg >= config_.angle_deg ||
         (config_.interval_s > 0 && elapsed_s >= config_.interval_s);
}

void KeyframeSelector::accept(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot) {
  last_stamp_ = stamp;
  T_odom_last_ = T_odom_robot;
}

}  // namespace tslam::app
