#pragma once
// The one registration interface: ICP and the feature-based method are
// interchangeable behind it. Everything is expressed for T_target_source,
// which maps source-frame points into the target frame (p_t = T * p_s).
//
// Tangent convention (Hessian, information, prior, degenerate directions):
// 6-vectors [tx ty tz rx ry rz], a right perturbation in the SOURCE frame,
// T = T_hat * Exp(delta), translation in metres, rotation in radians.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "tslam/geometry/lie.hpp"
#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::registration {

using geometry::Matrix6d;
using geometry::Vector6d;

// An independent estimate of T_target_source (the EKF increment) with its
// information matrix (inverse covariance, tangent convention above, around
// T_target_source).
struct MotionPrior {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Identity();
};

struct RegistrationResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;  // a convergence criterion was met before the iteration cap
  int iterations = 0;
  // The overlap: source points with a target point within the correspondence
  // distance / source points (those the metric may match), in [0, 1]. Inliers
  // are the pairs that also passed the metric's checks (planarity, normals).
  double fitness = 0.0;
  double rmse_m = 0.0;  // RMS of the inlier residuals (point-to-plane or point-to-point)
  std::size_t inliers = 0;
  // Gauss-Newton Hessian J^T W J of the data term alone (no prior) at the
  // solution, in the tangent convention above.
  Matrix6d hessian = Matrix6d::Zero();
  // hessian / sigma^2 with sigma = max(rmse_m, IcpConfig::residual_sigma_m):
  // the match's information, for graph edge weights.
  Matrix6d information = Matrix6d::Zero();
  // Eigen-decomposition of the conditioning matrix hessian / inliers: the
  // mean squared constraint strength per direction (translations in m,
  // rotations in rad counted at a 1 m lever arm; a plane's normal direction
  // scores up to 1). Ascending; vectors are columns.
  Vector6d eigenvalues = Vector6d::Zero();
  Matrix6d eigenvectors = Matrix6d::Identity();
  // Unit tangent directions whose eigenvalue is below the degeneracy
  // threshold: the data does not constrain them (a featureless corridor's
  // axis: [1 0 0 0 0 0] in a corridor along source x).
  std::vector<Vector6d> degenerate_directions;
  bool prior_used = false;
  // Why registration failed (empty or tiny cloud, no correspondences, ...);
  // empty when it produced an estimate.
  std::string failure;
  double register_ms = 0.0;  // wall time of align()

  bool ok() const noexcept { return failure.empty(); }
  bool degenerate() const noexcept { return !degenerate_directions.empty(); }
};

class Registration {
 public:
  virtual ~Registration() = default;
  // Short method name ("icp", ...).
  virtual std::string name() const = 0;
  // Estimates T_target_source starting from `T_target_source_guess`. With a
  // prior, directions the data does not constrain keep the prior.
  virtual RegistrationResult align(const PreparedCloud& source, const PreparedCloud& target,
                                   const Eigen::Isometry3d& T_target_source_guess,
                                   const std::optional<MotionPrior>& prior = std::nullopt) const = 0;
};

}  // namespace tslam::registration
