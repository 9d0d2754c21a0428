#pragma once
// The one home of the SO(3)/SE(3) operations every module uses.
//
// Convention, everywhere in tunnelslam: a tangent vector of SE(3) is ordered
// (translation rho, rotation phi), and a pose is perturbed on the right,
// T * Exp(xi). Exp(rho, phi) = (V(phi) rho, Exp(phi)), where V is the left
// Jacobian of SO(3) (Barfoot, State Estimation for Robotics, eq. 7.85/7.86).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace tslam::geometry {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// [v]x: skew(v) * w == v.cross(w).
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Rodrigues: rotation vector -> rotation matrix; first order below 1e-10 rad,
// where the axis is undefined.
inline Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  if (angle < 1e-10) return Eigen::Matrix3d::Identity() + skew(phi);
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

// Rotation matrix -> rotation vector, angle in [0, pi].
inline Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Left Jacobian V(phi) of SO(3); its Taylor series to second order below
// 1e-5 rad, where the closed form loses digits to cancellation.
inline Eigen::Matrix3d leftJacobianSO3(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (angle < 1e-5) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double a2 = angle * angle;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(angle)) / a2 * K + (angle - std::sin(angle)) / (a2 * angle) * K * K;
}

// Right Jacobian of SO(3): Jr(phi) = Jl(-phi).
inline Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& phi) { return leftJacobianSO3(-phi); }

inline Eigen::Isometry3d expSE3(const Vector6d& xi) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d phi = xi.tail<3>();
  T.linear() = expSO3(phi);
  T.translation() = leftJacobianSO3(phi) * xi.head<3>();
  return T;
}

// The inverse of expSE3.
inline Vector6d logSE3(const Eigen::Isometry3d& T) {
  Vector6d xi;
  const Eigen::Vector3d phi = logSO3(T.linear());
  xi.tail<3>() = phi;
  xi.head<3>() = leftJacobianSO3(phi).inverse() * T.translation();
  return xi;
}

// Adjoint of T for the (rho, phi) ordering: Exp(Ad_T xi) = T Exp(xi) T^-1.
inline Matrix6d adjointSE3(const Eigen::Isometry3d& T) {
  Matrix6d ad = Matrix6d::Zero();
  const Eigen::Matrix3d R = T.linear();
  ad.topLeftCorner<3, 3>() = R;
  ad.topRightCorner<3, 3>() = skew(T.translation()) * R;
  ad.bottomRightCorner<3, 3>() = R;
  return ad;
}

}  // namespace tslam::geometry
