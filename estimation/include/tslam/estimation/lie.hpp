#pragma once
// The few SO(3)/SE(3) operations the filter and visual odometry need.
// Tangent vectors of SE(3) are ordered (translation rho, rotation phi), and a
// pose perturbation is applied on the right: T * Exp(xi).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tslam::estimation {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

Eigen::Matrix3d skew(const Eigen::Vector3d& v);
// Rodrigues: rotation vector -> rotation matrix, and back (angle in [0, pi]).
Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi);
Eigen::Vector3d logSO3(const Eigen::Matrix3d& R);
// Right Jacobian of SO(3) at phi.
Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& phi);
Eigen::Isometry3d expSE3(const Vector6d& xi);
Vector6d logSE3(const Eigen::Isometry3d& T);
// Adjoint of T for (rho, phi) ordering: Exp(Ad_T xi) = T Exp(xi) T^-1.
Matrix6d adjointSE3(const Eigen::Isometry3d& T);

}  // namespace tslam::estimation
