#include "tslam/registration/se3.hpp"

#include <cmath>

namespace tslam::registration {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Left Jacobian V of SO(3): translation part of Exp is V * rho.
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

}  // namespace

Eigen::Isometry3d expSE3(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d w = xi.tail<3>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double theta = w.norm();
  T.linear() = theta < 1e-12 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
  T.translation() = leftJacobian(w) * rho;
  return T;
}

Vector6d logSE3(const Eigen::Isometry3d& T) {
  const Eigen::AngleAxisd aa(T.rotation());
  const Eigen::Vector3d w = aa.angle() * aa.axis();
  Vector6d xi;
  xi.head<3>() = leftJacobian(w).inverse() * T.translation();
  xi.tail<3>() = w;
  return xi;
}

PoseError poseError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& reference) {
  const Eigen::Isometry3d delta = reference.inverse() * estimate;
  const double cos_angle = std::clamp((delta.rotation().trace() - 1.0) / 2.0, -1.0, 1.0);
  return {delta.translation().norm(), std::acos(cos_angle) * 180.0 / M_PI};
}

}  // namespace tslam::registration
