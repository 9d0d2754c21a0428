// Point-to-plane / point-to-point ICP, Gauss-Newton on SE(3) with IRLS robust
// weights. Jacobians for the right perturbation T * Exp(delta), delta =
// [rho; w] in the source frame: for p' = R p + t,
//   d p' / d rho = R,   d p' / d w = -R [p]x,
// so the point-to-plane row n^T (R p + t - q) has J = [m; p x m], m = R^T n.
// The symmetric row (R n_p + n_q)^T (R p + t - q) / 2 also turns the source
// normal, d (R n_p) / d w = -R [n_p]x, which adds n_p x (R^T d) / 2 to the
// rotation part, d = R p + t - q.
#include "tslam/registration/icp.hpp"

#include "tslam/geometry/lie.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "parallel.hpp"
#include "tslam/registration/se3.hpp"

namespace tslam::registration {

namespace {

using Clock = std::chrono::steady_clock;

// Sums over one chunk of source points (and, reduced, over all of them).
struct Accumulator {
  Matrix6d H = Matrix6d::Zero();  // sum w J J^T
  Vector6d g = Vector6d::Zero();  // sum w J r
  double weighted_error = 0.0;    // sum w r^2
  double squared_error = 0.0;     // sum r^2 (unweighted, for the RMSE)
  std::size_t inliers = 0;
  // Matchable source points with a target point within the correspondence
  // distance, whatever the metric's checks then made of the pair: the overlap.
  std::size_t overlapping = 0;

  Accumulator& operator+=(const Accumulator& o) {
    H += o.H;
    g += o.g;
    weighted_error += o.weighted_error;
    squared_error += o.squared_error;
    inliers += o.inliers;
    overlapping += o.overlapping;
    return *this;
  }
};

// The symmetric metric's source planarity check.
bool matchableSource(const IcpConfig& c, float source_planarity) {
  return c.metric != IcpMetric::Symmetric || source_planarity >= c.min_source_planarity;
}

double kernelWeight(const IcpConfig& c, double residual) {
  const double a = std::abs(residual);
  switch (c.kernel) {
    case RobustKernel::Huber: return a <= c.kernel_scale_m ? 1.0 : c.kernel_scale_m / a;
    case RobustKernel::Cauchy: return 1.0 / (1.0 + (a / c.kernel_scale_m) * (a / c.kernel_scale_m));
    case RobustKernel::None: break;
  }
  return 1.0;
}

class Linearisation {
 public:
  Linearisation(const IcpConfig& config, const PreparedCloud& source, const PreparedCloud& target)
      : c_(config),
        source_(source),
        target_(target),
        max_sq_(static_cast<float>(config.max_correspondence_distance_m * config.max_correspondence_distance_m)),
        min_cos_(config.max_normal_angle_deg >= 180.0 ? -2.0 : std::cos(config.max_normal_angle_deg * M_PI / 180.0)),
        needs_source_normal_(min_cos_ >= -1.0 || config.metric == IcpMetric::Symmetric) {}

  // Correspondences and normal equations at T_target_source, chunk by chunk,
  // reduced in chunk order.
  Accumulator operator()(const Eigen::Isometry3d& T) const {
    std::vector<Accumulator> parts(detail::chunkCount(source_.size()));
    detail::forEachChunk(source_.size(), c_.threads, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) addPoint(T, i, parts[chunk]);
    });
    Accumulator total;
    for (const auto& part : parts) total += part;
    return total;
  }

 private:
  void addPoint(const Eigen::Isometry3d& T, std::size_t i, Accumulator& acc) const {
    if (!matchableSource(c_, source_.planarity()[i])) return;  // no query for a point it may not match
    const Eigen::Vector3d p = source_.positions()[i].cast<double>();
    const Eigen::Vector3d p_target = T * p;
    KdTree::Neighbour nb;
    if (!target_.tree().nearestWithin(p_target.cast<float>(), max_sq_, nb)) return;
    ++acc.overlapping;
    const Eigen::Vector3d q = target_.positions()[nb.index].cast<double>();
    const Eigen::Vector3d n = target_.normals()[nb.index].cast<double>();
    // The source normal, in the target frame too, read and turned once (zero when unused).
    Eigen::Vector3d n_source = Eigen::Vector3d::Zero(), n_source_target = Eigen::Vector3d::Zero();
    if (needs_source_normal_) {
      n_source = source_.normals()[i].cast<double>();
      n_source_target = T.linear() * n_source;
    }
    if (!compatible(nb.index, n, n_source_target)) return;
    switch (c_.metric) {
      case IcpMetric::PointToPlane: addPlaneResidual(T, p, p_target, q, n, acc); return;
      case IcpMetric::Symmetric: addSymmetricResidual(T, p, n_source, n_source_target, p_target, q, n, acc); return;
      case IcpMetric::PointToPoint: addPointResidual(T, p, p_target, q, acc); return;
    }
  }

  bool compatible(std::size_t j, const Eigen::Vector3d& n_target, const Eigen::Vector3d& n_source_target) const {
    const bool plane_metric = c_.metric != IcpMetric::PointToPoint;
    if (plane_metric && (n_target.squaredNorm() == 0.0 || target_.planarity()[j] < c_.min_target_planarity))
      return false;
    if (!needs_source_normal_) return true;
    if (n_source_target.squaredNorm() == 0.0 || n_target.squaredNorm() == 0.0) return false;
    return n_source_target.dot(n_target) >= min_cos_;
  }

  void addPlaneResidual(const Eigen::Isometry3d& T, const Eigen::Vector3d& p, const Eigen::Vector3d& p_target,
                        const Eigen::Vector3d& q, const Eigen::Vector3d& n, Accumulator& acc) const {
    const double r = n.dot(p_target - q);
    const double w = kernelWeight(c_, r);
    const Eigen::Vector3d m = T.linear().transpose() * n;
    Vector6d J;
    J << m, p.cross(m);
    acc.H.noalias() += w * J * J.transpose();
    acc.g.noalias() += (w * r) * J;
    acc.weighted_error += w * r * r;
    acc.squared_error += r * r;
    ++acc.inliers;
  }

  // Both normals face their own sensor; a pair facing apart (the two sides
  // of a thin wall) is measured along the target's side.
  void addSymmetricResidual(const Eigen::Isometry3d& T, const Eigen::Vector3d& p, Eigen::Vector3d n_p,
                            Eigen::Vector3d Rn_p, const Eigen::Vector3d& p_target, const Eigen::Vector3d& q,
                            const Eigen::Vector3d& n_q, Accumulator& acc) const {
    if (Rn_p.dot(n_q) < 0.0) n_p = -n_p, Rn_p = -Rn_p;
    const Eigen::Vector3d d = p_target - q;
    const Eigen::Vector3d n_mean = 0.5 * (Rn_p + n_q);
    const double r = n_mean.dot(d);
    const double w = kernelWeight(c_, r);
    const Eigen::Vector3d m = T.linear().transpose() * n_mean;
    Vector6d J;
    J << m, p.cross(m) + 0.5 * n_p.cross(T.linear().transpose() * d);
    acc.H.noalias() += w * J * J.transpose();
    acc.g.noalias() += (w * r) * J;
    acc.weighted_error += w * r * r;
    acc.squared_error += r * r;
    ++acc.inliers;
  }

  void addPointResidual(const Eigen::Isometry3d& T, const Eigen::Vector3d& p, const Eigen::Vector3d& p_target,
                        const Eigen::Vector3d& q, Accumulator& acc) const {
    const Eigen::Vector3d r = p_target - q;
    const double w = kernelWeight(c_, r.norm());
    Eigen::Matrix<double, 3, 6> J;
    J << T.linear(), -T.linear() * geometry::skew(p);
    acc.H.noalias() += w * J.transpose() * J;
    acc.g.noalias() += w * J.transpose() * r;
    acc.weighted_error += w * r.squaredNorm();
    acc.squared_error += r.squaredNorm();
    ++acc.inliers;
  }

  const IcpConfig& c_;
  const PreparedCloud& source_;
  const PreparedCloud& target_;
  float max_sq_;
  double min_cos_;
  bool needs_source_normal_;  // the normal-angle check or the symmetric metric
};

// The data Hessian normalised by the inlier count, in scaled coordinates
// (delta = S * scaled; S = I: rotations in radians count as displacements at
// 1 m), and its eigen-decomposition. S stays explicit so a per-axis scaling
// is a one-line change.
struct Conditioning {
  Vector6d scale;
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig;
  Matrix6d degenerate_projector = Matrix6d::Zero();  // onto the flagged eigenvectors
  std::vector<int> degenerate;                       // flagged eigenvector columns
};

Conditioning analyse(const Matrix6d& H, std::size_t inliers, double threshold) {
  Conditioning c;
  c.scale = Vector6d::Ones();
  c.eig.compute(c.scale.asDiagonal() * H * c.scale.asDiagonal() /
                static_cast<double>(std::max<std::size_t>(inliers, 1)));
  for (int k = 0; k < 6; ++k) {
    if (c.eig.eigenvalues()[k] >= threshold) continue;
    c.degenerate.push_back(k);
    c.degenerate_projector += c.eig.eigenvectors().col(k) * c.eig.eigenvectors().col(k).transpose();
  }
  return c;
}

// One Gauss-Newton step, in scaled coordinates. The data's normal equations
// are projected off the degenerate eigenvectors (solution remapping): there
// the data's "information" is noise. Along them the prior decides, or,
// without one, the step is zero (the guess is kept). The prior also enters
// elsewhere as a soft term, where it is negligible against the data.
Vector6d solveStep(const Accumulator& acc, const Conditioning& c, double data_weight, const Eigen::Isometry3d& T,
                   const std::optional<MotionPrior>& prior) {
  const auto S = c.scale.asDiagonal();
  const Matrix6d keep = Matrix6d::Identity() - c.degenerate_projector;
  Matrix6d A = keep * (data_weight * (S * acc.H * S)) * keep;
  Vector6d b = -keep * (data_weight * (S * acc.g));
  if (prior) {
    const Matrix6d prior_info = S * prior->information * S;
    const Vector6d prior_error = c.scale.cwiseInverse().asDiagonal() * geometry::logSE3(prior->T_target_source.inverse() * T);
    A += prior_info;
    b -= prior_info * prior_error;
  } else {
    A += c.degenerate_projector * (A.trace() / 6.0 + 1.0);
  }
  return S * A.ldlt().solve(b);
}

void reportConditioning(const Conditioning& c, RegistrationResult& result) {
  result.eigenvalues = c.eig.eigenvalues();
  result.eigenvectors = c.eig.eigenvectors();
  for (int k : c.degenerate) {
    Vector6d direction = c.scale.asDiagonal() * result.eigenvectors.col(k);
    direction.normalize();
    // A sign convention so the same direction always reads the same way.
    Eigen::Index largest = 0;
    direction.cwiseAbs().maxCoeff(&largest);
    if (direction[largest] < 0) direction = -direction;
    result.degenerate_directions.push_back(direction);
  }
}

// Source points the metric may match at all: with the symmetric metric's
// source planarity check, the ones that pass it. The fitness is the overlap
// among them, so neither that check nor the target's reads as a poor overlap.
std::size_t matchableSourcePoints(const IcpConfig& c, const PreparedCloud& source) {
  if (c.metric != IcpMetric::Symmetric || c.min_source_planarity <= 0.0) return source.size();
  const auto& planarity = source.planarity();
  return static_cast<std::size_t>(
      std::count_if(planarity.begin(), planarity.end(), [&](float p) { return matchableSource(c, p); }));
}

std::string tooSmall(const char* which, std::size_t n, int min_points) {
  return std::string(which) + " cloud has " + std::to_string(n) +
         " points, fewer than min_points = " + std::to_string(min_points);
}

}  // namespace

IcpRegistration::IcpRegistration(IcpConfig config) : config_(config) {}

RegistrationResult IcpRegistration::align(const PreparedCloud& source, const PreparedCloud& target,
                                          const Eigen::Isometry3d& T_target_source_guess,
                                          const std::optional<MotionPrior>& prior) const {
  const auto start = Clock::now();
  RegistrationResult result;
  result.T_target_source = T_target_source_guess;
  result.prior_used = prior.has_value();
  const auto min_points = static_cast<std::size_t>(std::max(config_.min_points, 1));
  if (source.size() < min_points) result.failure = tooSmall("source", source.size(), config_.min_points);
  if (target.size() < min_points) result.failure = tooSmall("target", target.size(), config_.min_points);
  if (!result.ok()) return result;

  const Linearisation linearise(config_, source, target);
  const double data_weight = 1.0 / (config_.residual_sigma_m * config_.residual_sigma_m);
  Eigen::Isometry3d T = T_target_source_guess;
  Accumulator acc;
  double previous_error = std::numeric_limits<double>::infinity();
  for (int iteration = 0;; ++iteration) {
    acc = linearise(T);
    if (acc.inliers < min_points) {
      result.failure = "only " + std::to_string(acc.inliers) + " correspondences within " +
                       std::to_string(config_.max_correspondence_distance_m) +
                       " m (min_points = " + std::to_string(config_.min_points) + ")";
      break;
    }
    const double error = acc.weighted_error / static_cast<double>(acc.inliers);
    if (iteration > 0 && std::abs(previous_error - error) <= config_.relative_error_epsilon * previous_error)
      result.converged = true;
    if (result.converged || iteration == config_.max_iterations) break;
    previous_error = error;

    const Conditioning conditioning = analyse(acc.H, acc.inliers, config_.degeneracy_threshold);
    const Vector6d delta = solveStep(acc, conditioning, data_weight, T, prior);
    if (!delta.allFinite()) {
      result.failure = "singular normal equations at iteration " + std::to_string(iteration);
      break;
    }
    T = T * geometry::expSE3(delta);
    result.iterations = iteration + 1;
    result.converged =
        delta.head<3>().norm() < config_.translation_epsilon_m && delta.tail<3>().norm() < config_.rotation_epsilon_rad;
  }
  result.T_target_source = T;
  result.inliers = acc.inliers;
  result.fitness = static_cast<double>(acc.overlapping) /
                   static_cast<double>(std::max<std::size_t>(matchableSourcePoints(config_, source), 1));
  result.rmse_m = acc.inliers > 0 ? std::sqrt(acc.squared_error / static_cast<double>(acc.inliers)) : 0.0;
  result.hessian = acc.H;
  const double sigma = std::max(result.rmse_m, config_.residual_sigma_m);
  result.information = acc.H / (sigma * sigma);
  if (acc.inliers > 0) reportConditioning(analyse(acc.H, acc.inliers, config_.degeneracy_threshold), result);
  if (!result.ok()) result.converged = false;
  result.register_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return result;
}

}  // namespace tslam::registration
