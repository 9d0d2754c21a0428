#include "tslam/app/continuous_odometry.hpp"

#include <algorithm>

#include "tslam/geometry/lie.hpp"

namespace tslam::app {

ContinuousOdometry::ContinuousOdometry(double window_s, double max_extrapolation_s)
    : window_s_(window_s), max_extrapolation_s_(max_extrapolation_s) {}

// One step of the body twist (v, w), constant over dt, from a sample's pose.
Eigen::Isometry3d ContinuousOdometry::advance(const Sample& from, const Eigen::Vector3d& v_robot,
                                              const Eigen::Vector3d& w_robot, double dt_s) {
  geometry::Vector6d xi;
  xi << v_robot * dt_s, w_robot * dt_s;
  return from.T_odom_robot * geometry::expSE3(xi);
}

void ContinuousOdometry::append(const Sample& sample) {
  path_.push_back(sample);
  while (hal::toSeconds(path_.back().stamp - path_.front().stamp) > window_s_) path_.pop_front();
}

void ContinuousOdometry::add(const estimation::PoseTwist& posterior) {
  if (!path_.empty() && posterior.stamp <= path_.back().stamp) return;
  Sample next{posterior.stamp, posterior.T_odom_robot, posterior.v_robot, posterior.w_robot};
  if (!path_.empty()) {
    const Sample& last = path_.back();
    // The mean of both ends' twists: the trapezoid rule over the IMU interval.
    next.T_odom_robot = advance(last, 0.5 * (last.v_robot + posterior.v_robot),
                                0.5 * (last.w_robot + posterior.w_robot), hal::toSeconds(posterior.stamp - last.stamp));
  }
  append(next);
}

void ContinuousOdometry::addPose(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot) {
  if (!path_.empty() && stamp <= path_.back().stamp) return;
  Sample next{stamp, T_odom_robot, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (!path_.empty()) {
    const Sample& last = path_.back();
    const geometry::Vector6d twist =
        geometry::logSE3(last.T_odom_robot.inverse() * T_odom_robot) / hal::toSeconds(stamp - last.stamp);
    next.v_robot = twist.head<3>();
    next.w_robot = twist.tail<3>();
  }
  append(next);
}

std::optional<Eigen::Isometry3d> ContinuousOdometry::poseAt(hal::Time t) const {
  if (path_.empty() || t < path_.front().stamp) return std::nullopt;
  const Sample& newest = path_.back();
  if (t >= newest.stamp) {
    const double ahead_s = hal::toSeconds(t - newest.stamp);
    if (ahead_s > max_extrapolation_s_) return std::nullopt;
    return advance(newest, newest.v_robot, newest.w_robot, ahead_s);
  }
  const auto later =
      std::upper_bound(path_.begin(), path_.end(), t, [](hal::Time x, const Sample& s) { return x < s.stamp; });
  const Sample& before = *std::prev(later);
  const double fraction = hal::toSeconds(t - before.stamp) / hal::toSeconds(later->stamp - before.stamp);
  const geometry::Vector6d step = geometry::logSE3(before.T_odom_robot.inverse() * later->T_odom_robot);
  return before.T_odom_robot * geometry::expSE3(fraction * step);
}

}  // namespace tslam::app
