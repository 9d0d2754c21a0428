#include "tslam/registration/feature_registration.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "tslam/registration/se3.hpp"

namespace tslam::registration {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void checkFinite(const PreparedCloud& cloud) {
  const auto& p = cloud.positions();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p[i].allFinite())
      throw std::invalid_argument("feature registration: point " + std::to_string(i) + " has a non-finite coordinate");
}

// The matched key point positions, as 3 x n matrices (column k: match k).
struct MatchedPoints {
  Eigen::Matrix3Xd source, target;
  std::size_t size() const { return static_cast<std::size_t>(source.cols()); }
};

MatchedPoints matchedPoints(const FeatureCloud& source, const FeatureCloud& target,
                            const std::vector<DescriptorMatch>& matches) {
  MatchedPoints m{Eigen::Matrix3Xd(3, matches.size()), Eigen::Matrix3Xd(3, matches.size())};
  for (std::size_t k = 0; k < matches.size(); ++k) {
    m.source.col(static_cast<Eigen::Index>(k)) = source.positions[matches[k].source].cast<double>();
    m.target.col(static_cast<Eigen::Index>(k)) = target.positions[matches[k].target].cast<double>();
  }
  return m;
}

// Adjacency lists (ascending) of the edge-length consistency graph.
std::vector<std::vector<std::uint32_t>> consistencyGraph(const MatchedPoints& m, const RansacConfig& c) {
  const auto n = static_cast<Eigen::Index>(m.size());
  std::vector<std::vector<std::uint32_t>> adjacency(m.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double ds = (m.source.col(i) - m.source.col(j)).norm();
      const double dt = (m.target.col(i) - m.target.col(j)).norm();
      if (std::min(ds, dt) < c.min_edge_m || std::abs(ds - dt) > c.edge_tolerance_m) continue;
      adjacency[static_cast<std::size_t>(i)].push_back(static_cast<std::uint32_t>(j));
      adjacency[static_cast<std::size_t>(j)].push_back(static_cast<std::uint32_t>(i));
    }
  }
  return adjacency;
}

// Rigid least-squares fit (Umeyama, no scale) of the columns `cols`.
Eigen::Isometry3d fitRigid(const MatchedPoints& m, const std::vector<std::uint32_t>& cols) {
  Eigen::Matrix3Xd s(3, cols.size()), t(3, cols.size());
  for (std::size_t k = 0; k < cols.size(); ++k) {
    s.col(static_cast<Eigen::Index>(k)) = m.source.col(cols[k]);
    t.col(static_cast<Eigen::Index>(k)) = m.target.col(cols[k]);
  }
  return Eigen::Isometry3d(Eigen::umeyama(s, t, false));
}

std::vector<std::uint32_t> inliersOf(const MatchedPoints& m, const Eigen::Isometry3d& T, double distance_m) {
  const Eigen::Matrix3Xd residual = ((T.linear() * m.source).colwise() + T.translation()) - m.target;
  const double max_sq = distance_m * distance_m;
  std::vector<std::uint32_t> out;
  for (Eigen::Index k = 0; k < residual.cols(); ++k)
    if (residual.col(k).squaredNorm() <= max_sq) out.push_back(static_cast<std::uint32_t>(k));
  return out;
}

// Least-squares refit over the inliers until the inlier set stops changing.
std::vector<std::uint32_t> refit(const MatchedPoints& m, Eigen::Isometry3d& T, double distance_m) {
  std::vector<std::uint32_t> inliers = inliersOf(m, T, distance_m);
  for (int round = 0; round < 5 && inliers.size() >= 3; ++round) {
    const Eigen::Isometry3d T_new = fitRigid(m, inliers);
    std::vector<std::uint32_t> next = inliersOf(m, T_new, distance_m);
    if (next.size() < inliers.size()) break;
    T = T_new;
    if (next == inliers) break;
    inliers = std::move(next);
  }
  return inliers;
}

// A hypothesis and its support; the RANSAC keeps the best of each group of
// hypotheses that are not distinct from one another.
struct Mode {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::size_t inliers = 0;
};

bool distinct(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, const RansacConfig& c) {
  const PoseError e = poseError(a, b);
  return e.translation_m > c.distinct_translation_m || e.rotation_deg > c.distinct_rotation_deg;
}

class ModeTracker {
 public:
  explicit ModeTracker(const RansacConfig& c) : c_(c) {}
  void add(const Eigen::Isometry3d& T, std::size_t inliers) {
    for (auto& mode : modes_) {
      if (distinct(mode.T, T, c_)) continue;
      if (inliers > mode.inliers) mode = {T, inliers};
      return;
    }
    if (modes_.size() < kMaxModes) {
      modes_.push_back({T, inliers});
      return;
    }
    auto weakest = std::min_element(modes_.begin(), modes_.end(),
                                    [](const Mode& a, const Mode& b) { return a.inliers < b.inliers; });
    if (inliers > weakest->inliers) *weakest = {T, inliers};
  }
  // Modes, strongest first (stable, so equal supports keep their draw order).
  std::vector<Mode> ranked() const {
    std::vector<Mode> out = modes_;
    std::stable_sort(out.begin(), out.end(), [](const Mode& a, const Mode& b) { return a.inliers > b.inliers; });
    return out;
  }

 private:
  static constexpr std::size_t kMaxModes = 16;
  const RansacConfig& c_;
  std::vector<Mode> modes_;
};

// Common elements of two ascending lists.
void intersect(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b,
               std::vector<std::uint32_t>& out) {
  out.clear();
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
}

// Graph-guided RANSAC: triples that are already pairwise consistent.
ModeTracker ransac(const MatchedPoints& m, const RansacConfig& c) {
  const auto graph = consistencyGraph(m, c);
  std::vector<std::uint32_t> seeds;
  for (std::size_t i = 0; i < graph.size(); ++i)
    if (graph[i].size() >= 2) seeds.push_back(static_cast<std::uint32_t>(i));
  ModeTracker modes(c);
  if (seeds.empty()) return modes;
  std::mt19937_64 rng(c.seed);
  auto draw = [&rng](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  std::vector<std::uint32_t> common;
  for (int iteration = 0; iteration < c.iterations; ++iteration) {
    const std::uint32_t i = seeds[draw(seeds.size())];
    const std::uint32_t j = graph[i][draw(graph[i].size())];
    intersect(graph[i], graph[j], common);
    if (common.empty()) continue;
    const std::uint32_t k = common[draw(common.size())];
    const Eigen::Isometry3d T = fitRigid(m, {i, j, k});
    modes.add(T, inliersOf(m, T, c.inlier_distance_m).size());
  }
  return modes;
}

std::string count(const char* what, std::size_t n, const char* bound, double limit) {
  return std::to_string(n) + " " + what + " (" + bound + " " + std::to_string(limit) + ")";
}

void judge(FeatureMatch& match, const FeatureConfig& config) {
  if (match.inliers < static_cast<std::size_t>(config.min_inliers))
    match.failure = count("inliers", match.inliers, "min_inliers", config.min_inliers);
  else if (match.inlier_ratio < config.min_inlier_ratio)
    match.failure = "inlier ratio " + std::to_string(match.inlier_ratio) + " below min_inlier_ratio " +
                    std::to_string(config.min_inlier_ratio);
  else if (match.confidence < config.min_confidence) {
    match.ambiguous = true;
    match.failure = "ambiguous: a distinct hypothesis has " + std::to_string(match.runner_up_inliers) + " of " +
                    std::to_string(match.inliers) + " inliers (confidence " + std::to_string(match.confidence) +
                    " below min_confidence " + std::to_string(config.min_confidence) + ")";
  }
  match.reliable = match.failure.empty();
}

}  // namespace

FeatureCloud computeFeatures(const PreparedCloud& cloud, const FeatureConfig& config) {
  const auto start = Clock::now();
  checkFinite(cloud);
  FeatureCloud out;
  const std::vector<std::size_t> keypoints = detectIssKeypoints(cloud, config.iss);
  out.keypoints_detected = keypoints.size();
  FpfhFeatures features = computePersistentFpfh(cloud, keypoints, config.fpfh, config.persistence);
  out.positions.reserve(features.indices.size());
  for (std::size_t i : features.indices) out.positions.push_back(cloud.positions()[i]);
  out.descriptors = std::move(features.descriptors);
  out.compute_ms = msSince(start);
  return out;
}

double guessDistanceSquared(const Eigen::Isometry3d& T_guess, const Eigen::Isometry3d& T_candidate, double sigma_m,
                            double sigma_rad) {
  const Eigen::Isometry3d T_diff = T_guess.inverse() * T_candidate;
  const double dt = T_diff.translation().norm() / sigma_m;
  const double dr = Eigen::AngleAxisd(T_diff.rotation()).angle() / sigma_rad;
  return dt * dt + dr * dr;
}

FeatureMatch matchFeatures(const FeatureCloud& source, const FeatureCloud& target, const FeatureConfig& config) {
  const auto start = Clock::now();
  FeatureMatch match;
  const auto matches = matchDescriptors(source.descriptors, target.descriptors, config.mutual);
  match.correspondences = matches.size();
  const MatchedPoints points = matchedPoints(source, target, matches);
  std::vector<Mode> modes = ransac(points, config.ransac).ranked();
  const double inlier_distance = config.ransac.inlier_distance_m;
  if (!modes.empty()) {
    match.T_target_source = modes.front().T;
    match.inliers = refit(points, match.T_target_source, inlier_distance).size();
    for (std::size_t r = 1; r < modes.size(); ++r) {
      Eigen::Isometry3d T = modes[r].T;
      const std::size_t inliers = refit(points, T, inlier_distance).size();
      if (inliers > match.runner_up_inliers && distinct(T, match.T_target_source, config.ransac))
        match.T_runner_up = T, match.runner_up_inliers = inliers;
    }
  }
  if (match.correspondences > 0)
    match.inlier_ratio = static_cast<double>(match.inliers) / static_cast<double>(match.correspondences);
  if (match.inliers > 0)
    match.confidence =
        std::max(0.0, 1.0 - static_cast<double>(match.runner_up_inliers) / static_cast<double>(match.inliers));
  judge(match, config);
  match.match_ms = msSince(start);
  return match;
}

FeatureRegistration::FeatureRegistration(FeatureConfig config, IcpConfig icp) : config_(std::move(config)), icp_(icp) {}

FeatureAlignment FeatureRegistration::alignFeatures(const PreparedCloud& source, const FeatureCloud& source_features,
                                                    const PreparedCloud& target, const FeatureCloud& target_features,
                                                    const std::optional<MotionPrior>& prior) const {
  FeatureAlignment out;
  out.coarse = matchFeatures(source_features, target_features, config_);
  RegistrationResult& refined = out.refined;
  refined.T_target_source = out.coarse.T_target_source;
  if (out.coarse.ambiguous && config_.refine) return settleByRefinement(source, target, prior, std::move(out));
  if (!out.coarse.reliable) {
    refined.failure = "no reliable match: " + out.coarse.failure;
    return out;
  }
  if (!config_.refine) {
    refined.inliers = out.coarse.inliers;
    refined.fitness = static_cast<double>(out.coarse.inliers) /
                      static_cast<double>(std::max<std::size_t>(source_features.positions.size(), 1));
    refined.converged = true;
    return out;
  }
  refined = icp_.align(source, target, out.coarse.T_target_source, prior);
  checkRefined(refined);
  return out;
}

FeatureAlignment FeatureRegistration::settleByRefinement(const PreparedCloud& source, const PreparedCloud& target,
                                                         const std::optional<MotionPrior>& prior,
                                                         FeatureAlignment out) const {
  const RegistrationResult best = icp_.align(source, target, out.coarse.T_target_source, prior);
  const RegistrationResult runner_up = icp_.align(source, target, out.coarse.T_runner_up, prior);
  const double best_fitness = best.ok() ? best.fitness : 0.0;
  const double runner_up_fitness = runner_up.ok() ? runner_up.fitness : 0.0;
  const double margin = config_.ambiguity_fitness_margin;
  // Both converged to one pose: the two hypotheses were one basin, not an ambiguity.
  const bool one_pose =
      best.ok() && runner_up.ok() && !distinct(best.T_target_source, runner_up.T_target_source, config_.ransac);
  if (!one_pose && std::abs(best_fitness - runner_up_fitness) < margin) {
    out.refined = best;
    out.refined.failure = "no reliable match: " + out.coarse.failure + "; refined fitness " +
                          std::to_string(best_fitness) + " against " + std::to_string(runner_up_fitness) +
                          " (ambiguity_fitness_margin " + std::to_string(margin) + ")";
    return out;
  }
  out.settled_by_refinement = true;
  out.runner_up_chosen = !one_pose && runner_up_fitness > best_fitness;
  out.refined = out.runner_up_chosen ? runner_up : best;
  checkRefined(out.refined);
  return out;
}

void FeatureRegistration::checkRefined(RegistrationResult& refined) const {
  if (!refined.ok())
    refined.failure = "no reliable match: the ICP refinement failed: " + refined.failure;
  else if (refined.fitness < config_.min_refined_fitness)
    refined.failure = "no reliable match: refined overlap " + std::to_string(refined.fitness) +
                      " below min_refined_fitness " + std::to_string(config_.min_refined_fitness);
  else if (config_.reject_degenerate && refined.degenerate())
    refined.failure = "no reliable match: the refined match is degenerate (" +
                      std::to_string(refined.degenerate_directions.size()) +
                      " direction(s) the data do not constrain, so the feature fit is unchecked there)";
}

RegistrationResult FeatureRegistration::align(const PreparedCloud& source, const PreparedCloud& target,
                                              const Eigen::Isometry3d& T_target_source_guess,
                                              const std::optional<MotionPrior>& prior) const {
  const auto start = Clock::now();
  RegistrationResult result;
  result.T_target_source = T_target_source_guess;
  result.prior_used = prior.has_value();
  const auto min_points = static_cast<std::size_t>(std::max(icp_.config().min_points, 1));
  for (const auto& [which, cloud] : {std::pair{"source", &source}, std::pair{"target", &target}}) {
    if (cloud->size() < min_points) {
      result.failure = std::string(which) + " cloud has " + std::to_string(cloud->size()) +
                       " points, fewer than min_points = " + std::to_string(min_points);
      return result;
    }
  }
  std::string stage = "source cloud";
  try {
    const FeatureCloud source_features = computeFeatures(source, config_);
    stage = "target cloud";
    const FeatureCloud target_features = computeFeatures(target, config_);
    result = alignFeatures(source, source_features, target, target_features, prior).refined;
  } catch (const std::invalid_argument& e) {
    result.failure = stage + ": " + e.what();
  }
  if (!result.ok()) result.T_target_source = T_target_source_guess, result.converged = false;
  result.register_ms = msSince(start);
  return result;
}

}  // namespace tslam::registration
