#pragma once
// The estimation stage as the pipeline sees it: feed every sensor message,
// ask for the pose at any recent time. Owns the wheel kinematics, the
// visual odometry, the odometry-pose differencing and the EKF; messages of other streams are ignored.
#include <memory>
#include <optional>
#include <string>

#include "tslam/estimation/ekf.hpp"
#include "tslam/estimation/kinematics.hpp"
#include "tslam/estimation/odometry_pose.hpp"
#include "tslam/estimation/visual_odometry.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::estimation {

struct EstimationConfig {
  KinematicsConfig kinematics;
  EkfConfig ekf;
  VoConfig vo;
  OdometryPoseConfig odometry_pose;
};

struct ProcessResult {
  bool used = false;    // the message fed the filter
  std::string stream;   // "encoders", "imu", "camera", "odometry", or another (ignored)
  UpdateResult update;  // the filter's verdict, when the message reached it
  std::string reason;   // why it did not (first encoder message, VO no estimate, bad input)
};

class Odometry {
 public:
  explicit Odometry(EstimationConfig config, Eigen::Isometry3d T_odom_robot_start = Eigen::Isometry3d::Identity());
  ProcessResult process(const hal::SensorMessage& message);
  std::optional<PoseEstimate> poseAt(hal::Time t) const { return ekf_.poseAt(t); }
  const Ekf& ekf() const noexcept { return ekf_; }
  Ekf& ekf() noexcept { return ekf_; }
  const VoResult& lastVo() const noexcept { return last_vo_; }
  const EstimationConfig& config() const noexcept { return config_; }

 private:
  EstimationConfig config_;
  WheelOdometry wheels_;
  VisualOdometry vo_;
  OdometryPoseDifferencer odometry_poses_;
  Ekf ekf_;
  VoResult last_vo_;
};

}  // namespace tslam::estimation
