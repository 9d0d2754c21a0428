#include "tslam/app/scan_to_cloud.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace tslam::app {

hal::Time sweepEnd(const hal::LidarScan& scan) {
  float latest = 0.f;
  for (const auto& p : scan.points) latest = std::max(latest, p.time_offset_s);
  return scan.stamp + hal::fromSeconds(latest);
}

namespace {

// T_start_t (robot at sweep start <- robot at time t) at evenly spaced
// instants across the sweep; identity where the lookup has no answer.
std::vector<Eigen::Isometry3d> sweepMotion(const hal::LidarScan& scan, const PoseLookup& lookup, int samples,
                                           double sweep_s) {
  std::vector<Eigen::Isometry3d> motion(static_cast<std::size_t>(samples) + 1, Eigen::Isometry3d::Identity());
  const auto T_odom_start = lookup(scan.stamp);
  if (!T_odom_start) return motion;
  const Eigen::Isometry3d T_start_odom = T_odom_start->inverse();
  for (int i = 0; i <= samples; ++i) {
    const auto T_odom_t = lookup(scan.stamp + hal::fromSeconds(sweep_s * i / samples));
    if (T_odom_t) motion[static_cast<std::size_t>(i)] = T_start_odom * *T_odom_t;
  }
  return motion;
}

}  // namespace

registration::PointCloud lidarToRobot(const hal::LidarScan& scan, const Eigen::Isometry3d& T_robot_lidar,
                                      const PoseLookup& T_odom_robot_at, int samples) {
  const double sweep_s = hal::toSeconds(sweepEnd(scan) - scan.stamp);
  const bool deskew = T_odom_robot_at && sweep_s > 0 && samples > 0;
  const auto motion = deskew ? sweepMotion(scan, T_odom_robot_at, samples, sweep_s) : std::vector<Eigen::Isometry3d>{};

  registration::PointCloud cloud;
  cloud.reserve(scan.points.size());
  cloud.intensities.reserve(scan.points.size());
  cloud.times.reserve(scan.points.size());
  for (const auto& p : scan.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    Eigen::Vector3d p_robot = T_robot_lidar * Eigen::Vector3d(p.x, p.y, p.z);
    if (deskew) {
      // Interpolate the motion translation between the two nearest samples;
      // the rotation of the nearer one is exact enough over 1/samples of a sweep.
      const double u = std::clamp(static_cast<double>(p.time_offset_s) / sweep_s, 0.0, 1.0) * samples;
      const auto i = static_cast<std::size_t>(std::min(std::floor(u), static_cast<double>(samples - 1)));
      const double f = u - static_cast<double>(i);
      const Eigen::Isometry3d& a = motion[i];
      const Eigen::Isometry3d& b = motion[i + 1];
      const Eigen::Matrix3d& R = f < 0.5 ? a.linear() : b.linear();
      p_robot = R * p_robot + (1 - f) * a.translation() + f * b.translation();
    }
    cloud.positions.push_back(p_robot.cast<float>());
    cloud.intensities.push_back(p.intensity);
    cloud.times.push_back(p.time_offset_s);
  }
  return cloud;
}

registration::PointCloud rgbdToRobot(const hal::RgbdFrame& frame, const Eigen::Isometry3d& T_robot_camera, int stride) {
  registration::PointCloud cloud;
  if (!frame.valid() || stride < 1) return cloud;
  const auto& K = frame.intrinsics;
  for (int v = 0; v < K.height; v += stride)
    for (int u = 0; u < K.width; u += stride) {
      const std::uint16_t d =
          frame.depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(K.width) + static_cast<std::size_t>(u)];
      if (d == 0) continue;
      const double z = d * K.depth_scale_m;
      const Eigen::Vector3d p_camera((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
      cloud.positions.push_back((T_robot_camera * p_camera).cast<float>());
    }
  return cloud;
}

}  // namespace tslam::app
