#pragma once
// Point-to-plane (or point-to-point) ICP with Gauss-Newton steps on SE(3).
// Correspondence search and accumulation run on `threads` workers over
// fixed-size chunks summed in chunk order, so the result is bit-identical for
// any thread count.
//
// Degenerate directions and the prior: each iteration flags the eigenvectors
// of the data's conditioning matrix (see RegistrationResult) whose eigenvalue
// is below degeneracy_threshold, and projects the data's normal equations off
// them (solution remapping, Zhang, Kaess & Singh, ICRA 2016): along those
// directions the data's apparent information is sensor noise. There the prior
// (the EKF increment, with its information) sets the solution; without a
// prior the guess is kept. The prior also enters the other directions as a
// soft MAP term, next to the data's H / residual_sigma_m^2, where it is
// negligible. A soft prior alone is not enough: in a featureless tunnel the
// data's axial "information" is made by noise from thousands of points and
// outweighs the EKF's, so the estimate would still follow the noise
// (docs/benchmarks-history.md, Registration).
#include "tslam/registration/registration.hpp"

namespace tslam::registration {

// Symmetric is Rusinkiewicz's symmetric point-to-plane objective (SIGGRAPH
// 2019): the residual is measured along the mean of the source and target
// normals, r = (R n_p + n_q) . (R p + t - q) / 2, which is zero for any two
// points on a common circle. Point-to-plane against the target's tangent
// plane is not: on a curved wall a source point a distance s along the
// surface from its nearest target point is off that plane by ~s^2 / (2 R),
// always on the same side, and that pulls the match.
enum class IcpMetric { PointToPlane, PointToPoint, Symmetric };
enum class RobustKernel { None, Huber, Cauchy };

struct IcpConfig {
  IcpMetric metric = IcpMetric::PointToPlane;
  // Correspondences: nearest target point within this distance...
  double max_correspondence_distance_m = 1.0;
  // ...whose normal is within this angle of the transformed source normal
  // (180 disables the check; 90 rejects opposite-facing surfaces such as the
  // two sides of a thin wall). Off by default: estimated normals scatter, so
  // a check also drops good pairs; it pays where two views overlap in part
  // and points beyond one view would take partners round a corner (the
  // survey's configuration sets it; docs/benchmarks-history.md).
  double max_normal_angle_deg = 180.0;
  // ...and whose planarity is at least this (plane metrics only; 0 disables).
  double min_target_planarity = 0.0;
  // The symmetric metric also measures along the source's normal: a source
  // point less planar than this is not matched (0 disables). A normal fitted
  // across a crease, an occlusion edge or a thin object is tilted; tilted
  // normals times the offsets between two clouds' scan patterns (shifted by
  // the motion, one way ahead of the robot, the other way behind) make a yaw
  // torque, a yaw bias of every match that an open chain integrates and that
  // exact normals do not have. The result's fitness then counts only the source points that pass it.
  double min_source_planarity = 0.0;
  RobustKernel kernel = RobustKernel::Huber;
  double kernel_scale_m = 0.1;  // residual where the kernel starts down-weighting
  int max_iterations = 30;
  // Converged when the step is below both of these...
  double translation_epsilon_m = 1e-4;
  double rotation_epsilon_rad = 1e-4;
  // ...or the relative change of the weighted error is below this.
  double relative_error_epsilon = 1e-6;
  // Fewer source or target points (or inlier correspondences) than this: a
  // failed result.
  int min_points = 20;
  // Eigenvalues of the conditioning matrix (see RegistrationResult) below
  // this flag a degenerate direction: 0.01 means fewer than ~1% of the
  // inliers constrain it (a featureless tunnel's axis falls well below that,
  // a structured scene's weakest direction well above it).
  double degeneracy_threshold = 0.01;
  // Standard deviation of a residual, metres: weights the data against the
  // prior, and floors the RMSE when computing the result's information.
  double residual_sigma_m = 0.02;
  int threads = 1;  // worker threads; does not change the result
};

class IcpRegistration final : public Registration {
 public:
  explicit IcpRegistration(IcpConfig config = {});
  std::string name() const override { return "icp"; }
  RegistrationResult align(const PreparedCloud& source, const PreparedCloud& target,
                           const Eigen::Isometry3d& T_target_source_guess,
                           const std::optional<MotionPrior>& prior = std::nullopt) const override;
  const IcpConfig& config() const noexcept { return config_; }

 private:
  IcpConfig config_;
};

}  // namespace tslam::registration
