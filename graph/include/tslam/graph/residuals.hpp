#pragma once
// Edge errors in g2o's convention and their analytic Jacobians with respect
// to the solver's right perturbation of each pose.
//
// SE(3): E = Z^-1 * Ti^-1 * Tj, error = [t_E; vec(q_E)] with q_E's w >= 0;
//        perturbation T <- T Exp(dt, dw) (the SE(3) exponential:
//        (t + R V(dw) dt, R Exp(dw))), tangent order (dt, dw); to first
//        order (t + R dt, R Exp(dw)), which is what the Jacobians are.
// SE(2): error = [R_z^T (R_i^T (t_j - t_i) - t_z); wrap(th_j - th_i - th_z)];
//        perturbation (t + R dt, th + dth).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tslam/geometry/lie.hpp"

namespace tslam::graph {

using geometry::Matrix6d;
using geometry::Vector6d;

struct Se3Pose {  // the solver's working form of an SE(3) pose
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};
struct Se2Pose {
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double theta = 0.0;
};

Se3Pose toSe3(const Eigen::Isometry3d& T);
Eigen::Isometry3d fromSe3(const Se3Pose& p);
Se2Pose toSe2(const Eigen::Isometry3d& T);  // yaw and (x, y) of T
Eigen::Isometry3d fromSe2(const Se2Pose& p);

// Right retraction of the solver: x [+] delta. SE(3): T Exp(delta), the
// group exponential (same Jacobians at delta = 0 as t + R dt). The flat
// direction of a pose graph is a rigid turn of part of it about a pivot:
// with T Exp(delta) that is a one-parameter subgroup, a straight line in the
// tangent space, which the quadratic model follows; with t + R dt the
// translations must follow arcs and every Gauss-Newton step overshoots.
// SE(2): t + R dt, th + dth (the SE(2) exponential gave no consistent gain:
// it helped some graphs and slowed one whose start is far from the basin;
// docs/benchmarks-history.md, Pose graph).
Se3Pose retract(const Se3Pose& p, const Vector6d& delta);
Se2Pose retract(const Se2Pose& p, const Eigen::Vector3d& delta);

// Error of the measurement Z = T_i^-1 T_j; Jacobians optional.
Vector6d se3Error(const Se3Pose& Ti, const Se3Pose& Tj, const Se3Pose& Z, Matrix6d* J_i = nullptr,
                  Matrix6d* J_j = nullptr);
Eigen::Vector3d se2Error(const Se2Pose& Ti, const Se2Pose& Tj, const Se2Pose& Z, Eigen::Matrix3d* J_i = nullptr,
                         Eigen::Matrix3d* J_j = nullptr);

// Roll/pitch error of a pose against a measured up direction u_m (the
// world's z seen in the body frame, unit): e = B^T (R^T z_world), B two unit
// vectors across u_m, so e = 0 when the pose's up is u_m, whatever its
// heading, and |e| is the tilt error in radians for small errors. J is with
// respect to the right perturbation (dt, dw): d(R^T z) / dw = [R^T z]x.
Eigen::Vector2d attitudeError(const Se3Pose& T, const Eigen::Vector3d& up_measured,
                              Eigen::Matrix<double, 2, 6>* J = nullptr);
// B of attitudeError: the two unit vectors across `up` it measures along.
Eigen::Matrix<double, 3, 2> acrossBasis(const Eigen::Vector3d& up);

}  // namespace tslam::graph
