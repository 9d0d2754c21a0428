#pragma once
// Odometry for a robot that has nothing but its LIDAR (a KITTI sequence, a
// folder of scans): each scan is registered against the previous one,
// starting from the constant-velocity guess (the previous scan-to-scan
// motion, as KISS-ICP's motion model), and the chained motion is served as
// wheel-odometry-like OdometryPose messages, one just before each scan. The
// EKF, keyframes, SMS and graph then run as on any robot with odometry.
#include <Eigen/Geometry>
#include <deque>
#include <memory>
#include <optional>

#include "tslam/hal/source.hpp"
#include "tslam/registration/registration.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app {

struct LidarOdometryConfig {
  registration::RegistrationConfig registration;  // sampling, normals and ICP of the scan-to-scan match
  Eigen::Isometry3d T_robot_lidar = Eigen::Isometry3d::Identity();
};

struct LidarOdometryStats {
  std::size_t scans = 0;
  std::size_t failed = 0;  // registration failed: the constant-velocity guess was used
};

class LidarOdometrySource final : public hal::MessageSource {
 public:
  // `scans` must outlive this source; its other messages pass through.
  LidarOdometrySource(hal::MessageSource& scans, LidarOdometryConfig config);
  std::optional<hal::SensorMessage> next() override;
  std::vector<hal::StreamHealth> health() const override;
  const LidarOdometryStats& stats() const noexcept { return stats_; }

 private:
  hal::OdometryPose odometryFor(const hal::LidarScan& scan);

  hal::MessageSource& scans_;
  LidarOdometryConfig config_;
  std::unique_ptr<registration::Registration> registration_;
  std::optional<registration::PreparedCloud> previous_;
  std::optional<hal::Time> previous_stamp_;
  Eigen::Isometry3d T_odom_robot_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_prev_cur_last_ = Eigen::Isometry3d::Identity();  // the constant-velocity guess
  std::optional<hal::SensorMessage> queued_;
  LidarOdometryStats stats_;
};

}  // namespace tslam::app
