#include "tslam/app/lidar_odometry.hpp"

#include <utility>

#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::app {

LidarOdometrySource::LidarOdometrySource(hal::MessageSource& scans, LidarOdometryConfig config)
    : scans_(scans), config_(std::move(config)), registration_(registration::makeRegistration(config_.registration)) {}

std::optional<hal::SensorMessage> LidarOdometrySource::next() {
  if (queued_) return std::exchange(queued_, std::nullopt);
  std::optional<hal::SensorMessage> message = scans_.next();
  if (!message) return std::nullopt;
  const auto* scan = std::get_if<hal::LidarScan>(&*message);
  if (!scan) return message;
  hal::OdometryPose pose = odometryFor(*scan);
  queued_ = std::move(message);
  return pose;
}

hal::OdometryPose LidarOdometrySource::odometryFor(const hal::LidarScan& scan) {
  ++stats_.scans;
  auto current = registration::PreparedCloud::build(lidarToRobot(scan, config_.T_robot_lidar, {}),
                                                    config_.registration.sampling, config_.registration.normals);
  hal::OdometryPose pose;
  pose.stamp = scan.stamp;
  if (previous_ && previous_stamp_ && scan.stamp > *previous_stamp_) {
    const auto result = registration_->align(current, *previous_, T_prev_cur_last_);
    if (result.ok()) {
      T_prev_cur_last_ = result.T_target_source;
    } else {
      ++stats_.failed;  // keep moving as before: the constant-velocity model alone
    }
    T_odom_robot_ = T_odom_robot_ * T_prev_cur_last_;
    const double dt_s = hal::toSeconds(scan.stamp - *previous_stamp_);
    pose.linear_velocity_m_s = T_prev_cur_last_.translation() / dt_s;
    pose.angular_velocity_rad_s = Eigen::AngleAxisd(T_prev_cur_last_.linear()).axis() *
                                  Eigen::AngleAxisd(T_prev_cur_last_.linear()).angle() / dt_s;
    pose.velocity_known = true;
  }
  pose.T_odom_robot = T_odom_robot_;
  previous_ = std::move(current);
  previous_stamp_ = scan.stamp;
  return pose;
}

std::vector<hal::StreamHealth> LidarOdometrySource::health() const {
  auto out = scans_.health();
  hal::Health h;
  h.state = hal::HealthState::ok;
  h.messages = stats_.scans;
  h.garbage = stats_.failed;
  out.push_back({"lidar_odometry", h});
  return out;
}

}  // namespace tslam::app
