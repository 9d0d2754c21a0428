#include "tslam/estimation/odometry_pose.hpp"

#include <cmath>
#include <utility>

namespace tslam::estimation {

Matrix6d OdometryPoseDifferencer::incrementCovariance(const Eigen::Isometry3d& T_from_to) const {
  const auto& c = config_;
  const double distance = T_from_to.translation().head<2>().norm();
  const double turn = std::abs(Eigen::AngleAxisd(T_from_to.linear()).angle());
  const double sigma_xy = c.translation_sigma_m + c.translation_sigma_per_m * distance;
  const double sigma_yaw =
      c.rotation_sigma_rad + c.rotation_sigma_per_rad * turn + c.rotation_sigma_rad_per_m * distance;
  Vector6d sigma;
  sigma << sigma_xy, sigma_xy, c.out_of_plane_sigma_m, c.out_of_plane_sigma_rad, c.out_of_plane_sigma_rad, sigma_yaw;
  return Matrix6d(sigma.cwiseProduct(sigma).asDiagonal());
}

OdometryPoseResult OdometryPoseDifferencer::update(const hal::OdometryPose& pose) {
  OdometryPoseResult result;
  if (!pose.T_odom_robot.matrix().allFinite()) {
    result.rejection = "odometry: NaN or infinite pose";
    return result;
  }
  const std::optional<hal::OdometryPose> previous = std::exchange(previous_, pose);
  if (!previous) return result;
  const double dt = hal::toSeconds(pose.stamp - previous->stamp);
  if (dt <= 0.0) {
    previous_ = previous;  // keep the older reference: this message is out of order
    result.rejection = dt == 0.0 ? "odometry: same stamp as the previous pose" : "odometry: time went backwards";
    return result;
  }
  if (dt > config_.max_interval_s) {
    result.rejection = "odometry: gap of " + std::to_string(dt) + " s, differencing restarted";
    return result;
  }
  OdometryIncrement increment;
  increment.stamp_from = previous->stamp;
  increment.stamp = pose.stamp;
  increment.T_from_to_robot = previous->T_odom_robot.inverse() * pose.T_odom_robot;
  increment.covariance = incrementCovariance(increment.T_from_to_robot);
  result.increment = increment;
  return result;
}

}  // namespace tslam::estimation
