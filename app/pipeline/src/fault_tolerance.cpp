#include "tslam/app/fault_tolerance.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "tslam/geometry/rotation.hpp"
#include "tslam/registration/se3.hpp"

namespace tslam::app {

using registration::Matrix6d;

namespace {

using geometry::kDegToRad;

// Angle between the z axes of two orientations: roll/pitch disagreement.
double tiltAngle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = std::clamp(R_a.col(2).dot(R_b.col(2)), -1.0, 1.0);
  return std::acos(c);
}

// Symmetric, with the round-off of the projections below (eigenvalues of
// -1e-12 where a direction got no information) clamped to zero.
Matrix6d positiveSemiDefinite(const Matrix6d& information) {
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(0.5 * (information + information.transpose()));
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

const char* toString(SmsVerdict verdict) noexcept {
  switch (verdict) {
    case SmsVerdict::accepted: return "accepted";
    case SmsVerdict::failed: return "failed";
    case SmsVerdict::ekf_disagreement: return "ekf_disagreement";
    case SmsVerdict::out_of_plane: return "out_of_plane";
    case SmsVerdict::low_fitness: return "low_fitness";
    case SmsVerdict::first_keyframe: return "first_keyframe";
  }
  return "unknown";
}

SmsVerdict judgeSmsIncrement(const registration::RegistrationResult& result, const Eigen::Isometry3d& T_prev_cur_ekf,
                             const Matrix6d& odometry_information, bool from_features,
                             const FaultToleranceConfig& config) {
  if (!result.ok()) return SmsVerdict::failed;
  // (e) fitness threshold.
  if (config.check_fitness && result.fitness < config.min_fitness) return SmsVerdict::low_fitness;
  // (d) a ground robot does not tilt on its own: roll/pitch must follow the EKF's.
  if (config.check_planar_motion &&
      tiltAngle(result.T_target_source.linear(), T_prev_cur_ekf.linear()) > config.max_out_of_plane_deg * kDegToRad)
    return SmsVerdict::out_of_plane;
  // (a) agreement with the EKF increment: absolute, and relative to the
  // increment's own uncertainty (a 0.5 m limit says nothing on an 8 cm step).
  if (config.check_ekf_agreement && !from_features) {
    const Eigen::Isometry3d T_diff = T_prev_cur_ekf.inverse() * result.T_target_source;
    const registration::Vector6d e = geometry::logSE3(T_diff);  // its rotation part is the rotation vector
    if (T_diff.translation().norm() > config.max_ekf_disagreement_m ||
        e.tail<3>().norm() > config.max_ekf_disagreement_deg * kDegToRad ||
        e.dot(odometry_information * e) > config.max_ekf_disagreement_chi2)
      return SmsVerdict::ekf_disagreement;
  }
  return SmsVerdict::accepted;
}

Matrix6d matchInformation(const registration::RegistrationResult& result, const FaultToleranceConfig& config,
                          bool handle_degeneracy, const Matrix6d& information_degenerate) {
  Matrix6d info = result.information;
  // (f) match quality in the weight.
  if (config.fitness_weighting) info *= result.fitness;
  // ICP's information assumes independent residuals and is far too
  // confident; no match is trusted beyond edge_sigma_floor_m.
  const double strongest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(info.topLeftCorner<3, 3>()).eigenvalues()(2);
  const double ceiling = 1.0 / (config.edge_sigma_floor_m * config.edge_sigma_floor_m);
  if (strongest > ceiling) info *= ceiling / strongest;
  // Degenerate directions: no information from the match there; the
  // caller's instead (the EKF increment's for odometry edges, none for a
  // neighbour, whose guess there is the graph's own estimate).
  if (handle_degeneracy && result.degenerate()) {
    Eigen::MatrixXd directions(6, static_cast<Eigen::Index>(result.degenerate_directions.size()));
    for (std::size_t i = 0; i < result.degenerate_directions.size(); ++i)
      directions.col(static_cast<Eigen::Index>(i)) = result.degenerate_directions[i];
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(directions).householderQ() *
                              Eigen::MatrixXd::Identity(6, directions.cols());
    const Matrix6d in_degenerate = Q * Q.transpose();
    const Matrix6d constrained = Matrix6d::Identity() - in_degenerate;
    info = constrained * info * constrained + in_degenerate * information_degenerate * in_degenerate;
  }
  return positiveSemiDefinite(info);
}

}  // namespace tslam::app
