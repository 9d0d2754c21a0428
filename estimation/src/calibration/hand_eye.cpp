#include "tslam/estimation/calibration/hand_eye.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "tslam/geometry/rotation.hpp"
#include "tslam/geometry/lie.hpp"

namespace tslam::estimation::calibration {

namespace {

using geometry::kDegToRad;
// Rotation axes whose second singular value is below this fraction of the
// first all lie along one axis: planar driving (or turning about one axis).
constexpr double kSingleAxisRatio = 0.1;

struct Extrinsic {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = t;
    return T;
  }
};

Extrinsic perturbed(const Extrinsic& M, const Vector6d& delta) {
  return {geometry::expSO3(delta.tail<3>()) * M.R, M.t + delta.head<3>()};
}

double rotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// r = [t; log R] of E = Tr^-1 * (M Ts M^-1): the reference motion against
// the sensor motion seen from the robot, in the robot frame at t1.
Vector6d residual(const MotionPair& pair, const Extrinsic& M) {
  const Eigen::Isometry3d T_M = M.isometry();
  const Eigen::Isometry3d E = pair.T_robot0_robot1.inverse() * (T_M * pair.T_sensor0_sensor1 * T_M.inverse());
  Vector6d r;
  r.head<3>() = E.translation();
  r.tail<3>() = geometry::logSO3(E.linear());
  return r;
}

// Central differences: residual() is cheap and the perturbation decoupled,
// so an analytic Jacobian would buy nothing measurable here.
Matrix6d jacobian(const MotionPair& pair, const Extrinsic& M) {
  constexpr double h = 1e-6;
  Matrix6d J;
  for (int k = 0; k < 6; ++k) {
    Vector6d d = Vector6d::Zero();
    d[k] = h;
    J.col(k) = (residual(pair, perturbed(M, d)) - residual(pair, perturbed(M, -d))) / (2 * h);
  }
  return J;
}

Vector6d nominalWeights(const HandEyeConfig& c) {
  const double wt = 1.0 / (c.pair_sigma_m * c.pair_sigma_m);
  const double sr = c.pair_sigma_deg * kDegToRad;
  const double wr = 1.0 / (sr * sr);
  Vector6d w;
  w << wt, wt, wt, wr, wr, wr;
  return w;
}

double kernelWeight(const HandEyeConfig& c, double s) {
  const double k = c.kernel_width;
  switch (c.kernel) {
    case RobustKernel::none: return 1.0;
    case RobustKernel::huber: return s <= k ? 1.0 : k / s;
    case RobustKernel::cauchy: return 1.0 / (1.0 + (s / k) * (s / k));
  }
  return 1.0;
}

double kernelCost(const HandEyeConfig& c, double s) {
  const double k = c.kernel_width;
  switch (c.kernel) {
    case RobustKernel::none: return 0.5 * s * s;
    case RobustKernel::huber: return s <= k ? 0.5 * s * s : k * s - 0.5 * k * k;
    case RobustKernel::cauchy: return 0.5 * k * k * std::log1p((s / k) * (s / k));
  }
  return 0.5 * s * s;
}

double normalised(const Vector6d& r, const Vector6d& w) { return std::sqrt(r.cwiseProduct(w).dot(r)); }

// ---- pair selection ----

std::vector<std::size_t> selectPairs(const std::vector<MotionPair>& pairs, const HandEyeConfig& c,
                                     std::vector<RejectedPair>& rejected) {
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const MotionPair& p = pairs[i];
    if (!p.sensor_valid) {
      rejected.push_back({i, "sensor motion failed: " + p.failure});
      continue;
    }
    if (!p.T_robot0_robot1.matrix().allFinite() || !p.T_sensor0_sensor1.matrix().allFinite()) {
      rejected.push_back({i, "non-finite motion"});
      continue;
    }
    const double moved_m = p.T_robot0_robot1.translation().norm();
    const double turned_deg = rotationAngle(p.T_robot0_robot1.linear()) / kDegToRad;
    if (moved_m < c.min_translation_m && turned_deg < c.min_rotation_deg) {
      std::ostringstream why;
      why << "motion too small (" << moved_m << " m, " << turned_deg << " deg)";
      rejected.push_back({i, why.str()});
      continue;
    }
    used.push_back(i);
  }
  return used;
}

// ---- closed form ----

// A unit vector nearly along a coordinate axis (the vertical offset) is
// taken as exactly that axis, so a value kept there stays exact.
Eigen::VectorXd snapped(const Eigen::VectorXd& v) {
  Eigen::Index k = 0;
  v.cwiseAbs().maxCoeff(&k);
  if (std::abs(v[k]) < 0.99) return v;
  return Eigen::VectorXd::Unit(v.size(), k);
}

// Orthonormal basis (columns) of the complement of the unit vectors `fixed`.
Eigen::MatrixXd complementBasis(const std::vector<Eigen::VectorXd>& fixed, Eigen::Index n) {
  Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(n, n);
  if (!fixed.empty()) {
    Eigen::MatrixXd U(n, static_cast<Eigen::Index>(fixed.size()));
    for (std::size_t k = 0; k < fixed.size(); ++k) U.col(static_cast<Eigen::Index>(k)) = fixed[k];
    projector -= U * (U.transpose() * U).inverse() * U.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(projector);
  return eig.eigenvectors().rightCols(n - static_cast<Eigen::Index>(fixed.size()));  // eigenvalue 1
}

// Directions of the information H whose predicted standard deviation exceeds
// max_sigma, snapped to an axis where they nearly are one.
std::vector<Eigen::VectorXd> unexcitedDirections(const Eigen::MatrixXd& H, double max_sigma,
                                                 std::vector<double>* sigmas = nullptr) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  std::vector<Eigen::VectorXd> fixed;
  for (Eigen::Index i = 0; i < H.rows(); ++i) {
    const double lambda = eig.eigenvalues()[i];
    const double sigma = lambda > 0.0 ? 1.0 / std::sqrt(lambda) : std::numeric_limits<double>::infinity();
    if (sigma <= max_sigma) continue;
    fixed.push_back(snapped(eig.eigenvectors().col(i)));
    if (sigmas != nullptr) sigmas->push_back(sigma);
  }
  return fixed;
}

// Least squares A x = y with rows of standard deviation `sigma`; directions of
// x whose predicted standard deviation exceeds max_sigma keep x_prior's value.
Eigen::VectorXd solveKeepingPrior(const Eigen::MatrixXd& A, const Eigen::VectorXd& y, const Eigen::VectorXd& x_prior,
                                  double sigma, double max_sigma) {
  const Eigen::MatrixXd H = A.transpose() * A / (sigma * sigma);
  const Eigen::VectorXd g = A.transpose() * (y - A * x_prior) / (sigma * sigma);
  const Eigen::MatrixXd B = complementBasis(unexcitedDirections(H, max_sigma), H.rows());
  if (B.cols() == 0) return x_prior;
  return x_prior + B * (B.transpose() * H * B).ldlt().solve(B.transpose() * g);
}

struct RotationInit {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  bool single_axis = false;
  Eigen::Vector3d axis_robot = Eigen::Vector3d::UnitZ();  // the one axis, when single_axis
};

// a_i = R b_i for the rotation vectors of Tr and Ts (Kabsch).
RotationInit closedFormRotation(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used,
                                const HandEyeConfig& c) {
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  std::size_t rotating = 0;
  for (std::size_t i : used) {
    const Eigen::Vector3d a = geometry::logSO3(pairs[i].T_robot0_robot1.linear());
    if (a.norm() < c.axis_min_rotation_deg * kDegToRad) continue;
    const Eigen::Vector3d b = geometry::logSO3(pairs[i].T_sensor0_sensor1.linear());
    B += b * a.transpose();
    ++rotating;
  }
  if (rotating < 2) {
    std::ostringstream why;
    why << "only " << rotating << " pair(s) rotate more than " << c.axis_min_rotation_deg
        << " deg: the sensor's rotation cannot be found (drive turns)";
    throw CalibrationError(why.str());
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1.0 : 1.0;
  RotationInit init;
  init.R = V * D * U.transpose();
  init.single_axis = svd.singularValues()[1] < kSingleAxisRatio * svd.singularValues()[0];
  init.axis_robot = V.col(0);
  return init;
}

// One rotation axis n: R = Rot(n, phi) R0 with phi unknown, found with t
// from the translations (linear in t, cos phi, sin phi).
Eigen::Matrix3d angleAboutSingleAxis(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used,
                                     const RotationInit& init, const Eigen::Vector3d& t_prior, const HandEyeConfig& c) {
  const Eigen::Vector3d n = init.axis_robot;
  Eigen::MatrixXd A(3 * used.size(), 5);
  Eigen::VectorXd y(3 * used.size());
  for (std::size_t k = 0; k < used.size(); ++k) {
    const MotionPair& p = pairs[used[k]];
    const Eigen::Vector3d v = init.R * p.T_sensor0_sensor1.translation();
    const Eigen::Vector3d v_along = n * n.dot(v);
    A.block<3, 3>(3 * k, 0) = p.T_robot0_robot1.linear() - Eigen::Matrix3d::Identity();
    A.block<3, 1>(3 * k, 3) = -(v - v_along);
    A.block<3, 1>(3 * k, 4) = -n.cross(v);
    y.segment<3>(3 * k) = v_along - p.T_robot0_robot1.translation();
  }
  Eigen::VectorXd prior(5);
  prior << t_prior, 1.0, 0.0;
  const Eigen::VectorXd x = solveKeepingPrior(A, y, prior, c.pair_sigma_m, c.max_excited_sigma);
  if (std::hypot(x[3], x[4]) < 1e-6)
    throw CalibrationError("the motions turn about one axis and do not translate: the heading cannot be found");
  const double phi = std::atan2(x[4], x[3]);
  return Eigen::AngleAxisd(phi, n).toRotationMatrix() * init.R;
}

// (Ra - I) t = R tb - ta over all pairs.
Eigen::Vector3d closedFormTranslation(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used,
                                      const Eigen::Matrix3d& R, const Eigen::Vector3d& t_prior,
                                      const HandEyeConfig& c) {
  Eigen::MatrixXd A(3 * used.size(), 3);
  Eigen::VectorXd y(3 * used.size());
  for (std::size_t k = 0; k < used.size(); ++k) {
    const MotionPair& p = pairs[used[k]];
    A.block<3, 3>(3 * k, 0) = p.T_robot0_robot1.linear() - Eigen::Matrix3d::Identity();
    y.segment<3>(3 * k) = R * p.T_sensor0_sensor1.translation() - p.T_robot0_robot1.translation();
  }
  return solveKeepingPrior(A, y, t_prior, c.pair_sigma_m, c.max_excited_sigma);
}

struct ClosedForm {
  Extrinsic M;
  bool single_axis = false;
};

ClosedForm closedForm(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used,
                      const Extrinsic& configured, const HandEyeConfig& c) {
  const RotationInit rotation = closedFormRotation(pairs, used, c);
  Eigen::Matrix3d R = rotation.R;
  if (rotation.single_axis) R = angleAboutSingleAxis(pairs, used, rotation, configured.t, c);
  return {{R, closedFormTranslation(pairs, used, R, configured.t, c)}, rotation.single_axis};
}

// Pairs whose closed-form residual is far above the typical one (a wrong
// match) are left out of a second closed-form solve.
std::vector<std::size_t> trimmed(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used,
                                 const Extrinsic& M, const HandEyeConfig& c) {
  const Vector6d w = nominalWeights(c);
  std::vector<double> s;
  for (std::size_t i : used) s.push_back(normalised(residual(pairs[i], M), w));
  std::vector<double> sorted = s;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double gate = std::max(c.outlier_sigmas, 3.0 * sorted[sorted.size() / 2]);
  std::vector<std::size_t> kept;
  for (std::size_t k = 0; k < used.size(); ++k)
    if (s[k] <= gate) kept.push_back(used[k]);
  return kept;
}

// ---- refinement ----

struct NormalEquations {
  Matrix6d H = Matrix6d::Zero();
  Vector6d g = Vector6d::Zero();
  double cost = 0.0;
  double chi2 = 0.0;  // sum of weight * s^2
};

NormalEquations normalEquations(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used,
                                const Extrinsic& M, const HandEyeConfig& c, bool robust) {
  const Vector6d w = nominalWeights(c);
  NormalEquations ne;
  for (std::size_t i : used) {
    const Vector6d r = residual(pairs[i], M);
    const double s = normalised(r, w);
    const double k = robust ? kernelWeight(c, s) : 1.0;
    const Matrix6d J = jacobian(pairs[i], M);
    const Matrix6d JtW = J.transpose() * w.asDiagonal();
    ne.H += k * JtW * J;
    ne.g += k * JtW * r;
    ne.cost += robust ? kernelCost(c, s) : 0.5 * s * s;
    ne.chi2 += k * s * s;
  }
  return ne;
}

double robustCost(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used, const Extrinsic& M,
                  const HandEyeConfig& c) {
  const Vector6d w = nominalWeights(c);
  double cost = 0.0;
  for (std::size_t i : used) cost += kernelCost(c, normalised(residual(pairs[i], M), w));
  return cost;
}

struct Excitation {
  Eigen::MatrixXd excited;  // 6 x k orthonormal basis
  std::vector<UnexcitedDirection> unexcited;
};

// Splits the information (nominal weights, no kernel) into unexcited
// directions and the orthonormal complement the solver may move in.
Excitation excitation(const Matrix6d& H, const HandEyeConfig& c) {
  std::vector<double> sigmas;
  const std::vector<Eigen::VectorXd> fixed = unexcitedDirections(H, c.max_excited_sigma, &sigmas);
  Excitation e;
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    const Vector6d v = fixed[k];
    e.unexcited.push_back({v, sigmas[k], describeDirection(v)});
  }
  e.excited = complementBasis(fixed, 6);
  return e;
}

// Levenberg-Marquardt with iteratively reweighted residuals, stepping only
// in the excited directions.
Extrinsic refine(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used, Extrinsic M,
                 const Eigen::MatrixXd& B, const HandEyeConfig& c, int& iterations) {
  double lambda = 1e-4;
  iterations = 0;
  if (B.cols() == 0) return M;
  for (int it = 0; it < c.max_iterations; ++it) {
    iterations = it + 1;
    const NormalEquations ne = normalEquations(pairs, used, M, c, true);
    Eigen::MatrixXd Hb = B.transpose() * ne.H * B;
    const Eigen::VectorXd gb = B.transpose() * ne.g;
    bool improved = false;
    Vector6d delta = Vector6d::Zero();
    while (lambda < 1e8) {
      Eigen::MatrixXd damped = Hb;
      damped.diagonal() *= 1.0 + lambda;
      delta = B * damped.ldlt().solve(-gb);
      const Extrinsic candidate = perturbed(M, delta);
      if (robustCost(pairs, used, candidate, c) <= ne.cost) {
        M = candidate;
        lambda = std::max(lambda / 10.0, 1e-10);
        improved = true;
        break;
      }
      lambda *= 10.0;
    }
    if (!improved || delta.norm() < 1e-10) break;
  }
  return M;
}

// ---- report ----

void reportResiduals(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used, const Extrinsic& M,
                     const HandEyeConfig& c, HandEyeResult& result) {
  const Vector6d w = nominalWeights(c);
  double sum_t2 = 0.0, sum_r2 = 0.0;
  for (std::size_t i : used) {
    const Vector6d r = residual(pairs[i], M);
    PairResidual pr;
    pr.pair = i;
    pr.translation_m = r.head<3>().norm();
    pr.rotation_deg = r.tail<3>().norm() / kDegToRad;
    pr.normalised = normalised(r, w);
    pr.weight = kernelWeight(c, pr.normalised);
    pr.outlier = pr.normalised > c.outlier_sigmas;
    result.outliers += pr.outlier ? 1 : 0;
    sum_t2 += pr.translation_m * pr.translation_m;
    sum_r2 += pr.rotation_deg * pr.rotation_deg;
    result.residuals.push_back(pr);
  }
  result.rms_translation_m = std::sqrt(sum_t2 / static_cast<double>(used.size()));
  result.rms_rotation_deg = std::sqrt(sum_r2 / static_cast<double>(used.size()));
}

void reportCovariance(const std::vector<MotionPair>& pairs, const std::vector<std::size_t>& used, const Extrinsic& M,
                      const Excitation& e, const HandEyeConfig& c, HandEyeResult& result) {
  const NormalEquations ne = normalEquations(pairs, used, M, c, true);
  const auto dof = static_cast<double>(6 * used.size()) - static_cast<double>(e.excited.cols());
  result.variance_factor = dof > 0 ? ne.chi2 / dof : 1.0;
  const Eigen::MatrixXd& B = e.excited;
  if (B.cols() > 0) {
    const Eigen::MatrixXd Hb = B.transpose() * ne.H * B;
    result.covariance = result.variance_factor * B * Hb.inverse() * B.transpose();
  }
  for (const UnexcitedDirection& u : e.unexcited)
    result.covariance += c.configured_sigma * c.configured_sigma * u.direction * u.direction.transpose();
}

}  // namespace

std::string describeDirection(const Vector6d& direction) {
  static const char* const kNames[6] = {
      "translation along robot x",     "translation along robot y",      "translation along robot z (vertical offset)",
      "rotation about robot x (roll)", "rotation about robot y (pitch)", "rotation about robot z (yaw)"};
  static const char* const kShort[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  Eigen::Index largest = 0;
  direction.cwiseAbs().maxCoeff(&largest);
  if (std::abs(direction[largest]) > 0.95) return kNames[largest];
  std::ostringstream mixed;
  mixed.precision(2);
  const char* sep = "";
  for (int k = 0; k < 6; ++k) {
    if (std::abs(direction[k]) < 0.05) continue;
    mixed << sep << direction[k] << " " << kShort[k];
    sep = " + ";
  }
  return "mixed direction " + mixed.str();
}

HandEyeResult calibrateHandEye(const std::vector<MotionPair>& pairs, const Eigen::Isometry3d& T_robot_sensor_configured,
                               const HandEyeConfig& config) {
  HandEyeResult result;
  const std::vector<std::size_t> used = selectPairs(pairs, config, result.rejected);
  if (used.size() < config.min_pairs) {
    std::ostringstream why;
    why << "only " << used.size() << " usable motion pair(s) of " << pairs.size() << " (" << result.rejected.size()
        << " rejected), at least " << config.min_pairs << " needed";
    throw CalibrationError(why.str());
  }
  const Extrinsic configured{T_robot_sensor_configured.linear(), T_robot_sensor_configured.translation()};
  ClosedForm init = closedForm(pairs, used, configured, config);
  const std::vector<std::size_t> inliers = trimmed(pairs, used, init.M, config);
  if (inliers.size() >= config.min_pairs && inliers.size() < used.size())
    init = closedForm(pairs, inliers, configured, config);
  result.T_robot_sensor_closed_form = init.M.isometry();
  result.single_rotation_axis = init.single_axis;

  const Excitation e = excitation(normalEquations(pairs, used, init.M, config, false).H, config);
  const Extrinsic M = refine(pairs, used, init.M, e.excited, config, result.iterations);
  result.T_robot_sensor = M.isometry();
  result.unexcited = e.unexcited;
  reportResiduals(pairs, used, M, config, result);
  reportCovariance(pairs, used, M, e, config, result);
  return result;
}

}  // namespace tslam::estimation::calibration
