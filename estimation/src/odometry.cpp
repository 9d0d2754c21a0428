#include "tslam/estimation/odometry.hpp"

namespace tslam::estimation {

Odometry::Odometry(EstimationConfig config, Eigen::Isometry3d T_odom_robot_start)
    : config_(std::move(config)),
      wheels_(config_.kinematics),
      vo_(config_.vo),
      odometry_poses_(config_.odometry_pose),
      ekf_(config_.ekf, T_odom_robot_start) {}

ProcessResult Odometry::process(const hal::SensorMessage& message) {
  ProcessResult r;
  r.stream = hal::streamName(message);
  if (const auto* ticks = std::get_if<hal::EncoderTicks>(&message)) {
    const WheelOdometryResult w = wheels_.update(*ticks);
    if (!w.velocity) {
      r.reason = w.rejection.empty() ? "first encoder message: reference for the next interval" : w.rejection;
      return r;
    }
    r.update = ekf_.addWheel(*w.velocity);
  } else if (const auto* imu = std::get_if<hal::ImuSample>(&message)) {
    r.update = ekf_.addImu(*imu);
  } else if (const auto* pose = std::get_if<hal::OdometryPose>(&message)) {
    const OdometryPoseResult d = odometry_poses_.update(*pose);
    if (!d.increment) {
      r.reason = d.rejection.empty() ? "first odometry pose: reference for the next increment" : d.rejection;
      return r;
    }
    r.update = ekf_.addOdometry(*d.increment);
  } else if (const auto* frame = std::get_if<hal::RgbdFrame>(&message)) {
    if (!config_.ekf.vo.enabled) {
      r.reason = "visual odometry disabled";
      return r;
    }
    last_vo_ = vo_.process(*frame);
    if (!last_vo_.increment) {
      r.reason = "vo: " + last_vo_.reason;
      return r;
    }
    r.update = ekf_.addVo(*last_vo_.increment);
  } else {
    r.reason = "not an odometry stream";
    return r;
  }
  r.used = r.update.ok();
  if (!r.used) r.reason = r.update.reason;
  return r;
}

}  // namespace tslam::estimation
