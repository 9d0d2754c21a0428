#pragma once
// The EKF's motion as a continuous path: its posterior body twist integrated
// over time. The filter's posterior pose can jump when a correction reaches
// back in time (a gyro bias learnt at a stop turns the whole past heading,
// and with it the position hundreds of metres from the origin, by metres
// within a second); keyframe increments, deskewing, scan merging and the SMS
// guess need the motion, which the twist carries without the jump.
#include <Eigen/Geometry>
#include <deque>
#include <optional>

#include "tslam/estimation/ekf.hpp"

namespace tslam::app {

class ContinuousOdometry {
 public:
  // How far back poseAt() answers, and how far past the newest posterior it predicts.
  explicit ContinuousOdometry(double window_s = 10.0, double max_extrapolation_s = 0.1);

  // The filter's posteriors in time order (Ekf::latestPoseTwist() after each
  // update); one not after the newest is ignored. The first one starts the
  // path at its pose.
  void add(const estimation::PoseTwist& posterior);
  // T_odom_robot on the continuous path at t (interpolated; predicted with
  // the last twist up to max_extrapolation_s past the newest); nullopt
  // outside the window.
  std::optional<Eigen::Isometry3d> poseAt(hal::Time t) const;

 private:
  struct Sample {
    hal::Time stamp{};
    Eigen::Isometry3d T_odom_robot = Eigen::Isometry3d::Identity();
    Eigen::Vector3d v_robot = Eigen::Vector3d::Zero();
    Eigen::Vector3d w_robot = Eigen::Vector3d::Zero();
  };
  static Eigen::Isometry3d advance(const Sample& from, const Eigen::Vector3d& v_robot, const Eigen::Vector3d& w_robot,
                                   double dt_s);

  double window_s_;
  double max_extrapolation_s_;
  std::deque<Sample> path_;
};

}  // namespace tslam::app
