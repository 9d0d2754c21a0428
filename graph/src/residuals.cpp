#include "tslam/graph/residuals.hpp"

#include <cmath>
#include <numbers>

#include "tslam/geometry/rotation.hpp"

namespace tslam::graph {

namespace {

Eigen::Matrix2d rot2(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}

}  // namespace

Se3Pose toSe3(const Eigen::Isometry3d& T) { return {T.linear(), T.translation()}; }

Eigen::Isometry3d fromSe3(const Se3Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = p.R;
  T.translation() = p.t;
  return T;
}

Se2Pose toSe2(const Eigen::Isometry3d& T) {
  return {T.translation().head<2>(), geometry::yawOf(T.linear())};
}

Eigen::Isometry3d fromSe2(const Se2Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(p.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() << p.t, 0.0;
  return T;
}

// T Exp(xi): translation R V(dw) dt, so a constant twist moves a pose along a
// screw (a rigid rotation about a fixed axis is a straight line in delta).
Se3Pose retract(const Se3Pose& p, const Vector6d& delta) {
  Se3Pose out;
  out.t = p.t + p.R * (geometry::leftJacobianSO3(delta.tail<3>()) * delta.head<3>());
  out.R = p.R * geometry::expSO3(delta.tail<3>());
  return out;
}

Se2Pose retract(const Se2Pose& p, const Eigen::Vector3d& delta) {
  return {p.t + rot2(p.theta) * delta.head<2>(), geometry::wrapAngle(p.theta + delta.z())};
}

// Derivation: with A = Ti^-1 Tj, E = Z^-1 A. Perturbing j: t_E gains R_E dt,
// q_E becomes q_E (x) (1, dw/2). Perturbing i: t_A gains -dt + [t_A]x dw and
// R_E becomes Exp(-R_z^T dw) R_E, a left perturbation of q_E.
Vector6d se3Error(const Se3Pose& Ti, const Se3Pose& Tj, const Se3Pose& Z, Matrix6d* J_i, Matrix6d* J_j) {
  const Eigen::Matrix3d R_a = Ti.R.transpose() * Tj.R;
  const Eigen::Vector3d t_a = Ti.R.transpose() * (Tj.t - Ti.t);
  const Eigen::Matrix3d R_e = Z.R.transpose() * R_a;
  Eigen::Quaterniond q_e(R_e);
  if (q_e.w() < 0) q_e.coeffs() = -q_e.coeffs();
  Vector6d e;
  e.head<3>() = Z.R.transpose() * (t_a - Z.t);
  e.tail<3>() = q_e.vec();
  if (J_i || J_j) {
    const Eigen::Matrix3d wI = q_e.w() * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d qx = geometry::skew(q_e.vec());
    if (J_j) {
      J_j->setZero();
      J_j->topLeftCorner<3, 3>() = R_e;
      J_j->bottomRightCorner<3, 3>() = 0.5 * (wI + qx);
    }
    if (J_i) {
      J_i->setZero();
      J_i->topLeftCorner<3, 3>() = -Z.R.transpose();
      J_i->topRightCorner<3, 3>() = Z.R.transpose() * geometry::skew(t_a);
      J_i->bottomRightCorner<3, 3>() = -0.5 * (wI - qx) * Z.R.transpose();
    }
  }
  return e;
}

Eigen::Vector3d se2Error(const Se2Pose& Ti, const Se2Pose& Tj, const Se2Pose& Z, Eigen::Matrix3d* J_i,
                         Eigen::Matrix3d* J_j) {
  const Eigen::Matrix2d Ri = rot2(Ti.theta);
  const Eigen::Matrix2d RzT = rot2(Z.theta).transpose();
  const Eigen::Vector2d t_a = Ri.transpose() * (Tj.t - Ti.t);
  Eigen::Vector3d e;
  e.head<2>() = RzT * (t_a - Z.t);
  e.z() = geometry::wrapAngle(Tj.theta - Ti.theta - Z.theta);
  if (J_j) {
    J_j->setZero();
    J_j->topLeftCorner<2, 2>() = RzT * rot2(Tj.theta - Ti.theta);
    (*J_j)(2, 2) = 1.0;
  }
  if (J_i) {
    J_i->setZero();
    J_i->topLeftCorner<2, 2>() = -RzT;
    J_i->block<2, 1>(0, 2) = RzT * Eigen::Vector2d(t_a.y(), -t_a.x());  // -J t_a, J = rot(90 deg)
    (*J_i)(2, 2) = -1.0;
  }
  return e;
}

Eigen::Matrix<double, 3, 2> acrossBasis(const Eigen::Vector3d& up) {
  // The axis least aligned with `up` makes the best-conditioned cross product.
  Eigen::Index least = 0;
  up.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d first = up.cross(Eigen::Vector3d::Unit(least)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B << first, up.cross(first).normalized();
  return B;
}

Eigen::Vector2d attitudeError(const Se3Pose& T, const Eigen::Vector3d& up_measured, Eigen::Matrix<double, 2, 6>* J) {
  const Eigen::Matrix<double, 3, 2> B = acrossBasis(up_measured);
  const Eigen::Vector3d up = T.R.transpose() * Eigen::Vector3d::UnitZ();
  if (J) {
    Eigen::Matrix3d up_skew;
    up_skew << 0, -up.z(), up.y(), up.z(), 0, -up.x(), -up.y(), up.x(), 0;
    J->leftCols<3>().setZero();
    J->rightCols<3>() = B.transpose() * up_skew;
  }
  return B.transpose() * up;
}

}  // namespace tslam::graph
