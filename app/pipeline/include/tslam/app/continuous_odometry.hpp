#pragma once
// The robot's motion as a continuous path, for keyframe increments,
// deskewing, scan merging and the SMS guess: either the EKF's posterior body
// twist integrated over time (add), or a base controller's odometry poses
// taken as they are (addPose). The filter's posterior pose can jump when a
// correction reaches back in time (a gyro bias learnt at a stop turns the
// whole past heading, and with it the position hundreds of metres from the
// origin, by metres within a second); the twist carries the motion without
// the jump. Between samples the path is the geodesic (constant body twist).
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
  // An odometry pose, in time order (one not after the newest is ignored);
  // the path passes through it exactly. Past the newest the path goes on
  // with the last interval's mean twist.
  void addPose(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot);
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
  void append(const Sample& sample);

  double window_s_;
  double max_extrapolation_s_;
  std::deque<Sample> path_;
};

}  // namespace tslam::app
