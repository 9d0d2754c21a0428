#pragma once
// Point-to-plane (or point-to-point) ICP with Gauss-Newton steps on SE(3).
// Correspondence search and accumulation run on `threads` workers over
// fixed-size chunks summed in chunk order, so the result is bit-identical for
// any thread count.
//
// Prior fusion: a soft prior. The prior's residual log(T_prior^-1 T) enters
// the normal equations with its information next to the data term
// H / residual_sigma_m^2 (a MAP estimate). Along directions the data
// constrains, the data's information is orders of magnitude larger and the
// prior changes nothing measurable; along degenerate ones (a featureless
// corridor's axis) the data's is ~0 and the prior holds. Chosen over solution
// remapping (projecting the update off the degenerate eigenvectors), which
// needs a hard eigenvalue threshold that flips behaviour discontinuously and
// throws away weak but real constraints; the soft prior degrades smoothly.
#include "tslam/registration/registration.hpp"

namespace tslam::registration {

enum class IcpMetric { PointToPlane, PointToPoint };
enum class RobustKernel { None, Huber, Cauchy };

struct IcpConfig {
  IcpMetric metric = IcpMetric::PointToPlane;
  // Correspondences: nearest target point within this distance...
  double max_correspondence_distance_m = 1.0;
  // ...whose normal is within this angle of the transformed source normal
  // (180 disables the check).
  double max_normal_angle_deg = 45.0;
  // ...and whose planarity is at least this (point-to-plane only; 0 disables).
  double min_target_planarity = 0.0;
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
  // this flag a degenerate direction.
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
