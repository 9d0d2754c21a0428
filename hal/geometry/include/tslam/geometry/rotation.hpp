#pragma once
// Angles and the roll-pitch-yaw convention of every config file, log and
// report: R = Rz(yaw) * Ry(pitch) * Rx(roll) (Z-Y-X, intrinsic), radians
// inside the code, degrees only where a name says so (rpy_deg, angle_deg).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace tslam::geometry {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

constexpr double degToRad(double angle_deg) { return angle_deg * kDegToRad; }
constexpr double radToDeg(double angle_rad) { return angle_rad * kRadToDeg; }

// Angle wrapped to (-pi, pi].
inline double wrapAngle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

inline Eigen::Matrix3d rotationFromRpy(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// (roll, pitch, yaw) of R, radians; pitch in [-pi/2, pi/2].
inline Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

// Heading of R: the yaw of its Z-Y-X decomposition (the x axis in the ground plane).
inline double yawOf(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// The pose of a config vector [x y z roll pitch yaw] (metres, radians).
// Any other length is a caller's error, never a silent identity mounting.
inline Eigen::Isometry3d poseFromXyzRpy(const std::vector<double>& xyz_rpy) {
  if (xyz_rpy.size() != 6)
    throw std::invalid_argument("a pose [x y z roll pitch yaw] needs 6 values, got " +
                                std::to_string(xyz_rpy.size()));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(xyz_rpy[0], xyz_rpy[1], xyz_rpy[2]);
  T.linear() = rotationFromRpy(xyz_rpy[3], xyz_rpy[4], xyz_rpy[5]);
  return T;
}

// Rotation about the world's z axis.
inline Eigen::Matrix3d rotationZ(double yaw_rad) {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace tslam::geometry
