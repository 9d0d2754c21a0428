// Loop closure beyond the neighbours' reach: candidates inside the current
// keyframe's uncertainty, registered from a place hypothesis (or found by a
// correlative search over their submap), gated.
#include "tslam/geometry/rotation.hpp"
#include "tslam/app/loop_closure.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace tslam::app {

namespace {

using geometry::kDegToRad;
// The place hypothesis's own uncertainty, as the ICP prior: the keyframe
// spacing along the path, and the graph's heading drift (degrees over the
// hundreds of metres it takes to be beyond the neighbours' reach). The prior
// only holds the directions the clouds do not constrain.
constexpr double kHypothesisSigmaM = 1.0;
constexpr double kHypothesisSigmaDeg = 5.0;
// Two closures are alternatives when they fit within this much of each
// other's fitness (as the feature fallback's ambiguity test).
constexpr double kAmbiguityFitness = 0.05;

Eigen::Matrix3d floored(const Eigen::Matrix3d& covariance, double sigma_floor_m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  const double floor = sigma_floor_m * sigma_floor_m;
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(floor).asDiagonal() * eig.eigenvectors().transpose();
}

// "The robot stands where the candidate stood": no translation, the graph's
// relative rotation.
Eigen::Isometry3d placeHypothesis(const Eigen::Isometry3d& T_world_candidate,
                                  const Eigen::Isometry3d& T_world_current) {
  Eigen::Isometry3d T_candidate_current = Eigen::Isometry3d::Identity();
  T_candidate_current.linear() = T_world_candidate.linear().transpose() * T_world_current.linear();
  return T_candidate_current;
}

registration::MotionPrior hypothesisPrior(const Eigen::Isometry3d& T_candidate_current) {
  registration::MotionPrior prior;
  prior.T_target_source = T_candidate_current;
  prior.information.setZero();
  const double sigma_rad = kHypothesisSigmaDeg * kDegToRad;
  prior.information.diagonal() << Eigen::Vector3d::Constant(1 / (kHypothesisSigmaM * kHypothesisSigmaM)),
      Eigen::Vector3d::Constant(1 / (sigma_rad * sigma_rad));
  return prior;
}

// The offset between two implied positions in the directions `closure`'s
// match constrains (its degenerate translation directions projected out, in
// its source frame): in a featureless stretch every hypothesis is held
// along the tunnel, and offsets there say nothing.
double constrainedOffset(const LoopClosure& closure, const Eigen::Vector3d& other_world) {
  const Eigen::Vector3d offset_robot =
      closure.T_world_implied.linear().transpose() * (other_world - closure.T_world_implied.translation());
  Eigen::Matrix3d constrained = Eigen::Matrix3d::Identity();
  for (const auto& direction : closure.result.degenerate_directions) {
    const Eigen::Vector3d t = direction.head<3>();
    if (t.squaredNorm() > 1e-12) constrained -= t.normalized() * t.normalized().transpose();
  }
  return (constrained * offset_robot).norm();
}

registration::IcpConfig coarseIcp(registration::IcpConfig icp, const LoopClosureConfig& config) {
  icp.max_correspondence_distance_m = config.coarse_correspondence_m;
  return icp;
}

}  // namespace

Eigen::Matrix3d gateCovariance(const Eigen::Matrix3d& marginal_world, const Eigen::Isometry3d& T_world_robot,
                               double travel_since_anchor_m, const LoopClosureConfig& config) {
  const double d = travel_since_anchor_m;
  const double along_m = config.drift_along_per_m * d;
  const double across_m = config.drift_heading_deg_per_m * kDegToRad * d * d / 2;
  const Eigen::Vector3d variance_robot(along_m * along_m, across_m * across_m, along_m * along_m);
  const Eigen::Matrix3d& R = T_world_robot.linear();
  return config.covariance_scale * marginal_world + R * variance_robot.asDiagonal() * R.transpose();
}

double positionGateDistanceSq(const Eigen::Vector3d& offset_world, const Eigen::Matrix3d& gate_covariance_world,
                              const LoopClosureConfig& config) {
  return offset_world.dot(floored(gate_covariance_world, config.sigma_floor_m).ldlt().solve(offset_world));
}

double gateExtent(const Eigen::Matrix3d& gate_covariance_world, const LoopClosureConfig& config) {
  const double largest_variance =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(gate_covariance_world, Eigen::EigenvaluesOnly).eigenvalues()(2);
  return std::sqrt(config.gate_chi2 * std::max(largest_variance, 0.0));
}

bool beyondNeighbourReach(const Eigen::Matrix3d& gate_covariance_world, double icp_basin_m,
                          const LoopClosureConfig& config) {
  return gateExtent(gate_covariance_world, config) > icp_basin_m;
}

std::vector<LoopCandidate> gateCandidates(const Eigen::Isometry3d& T_world_current,
                                          const Eigen::Matrix3d& gate_covariance_world,
                                          const std::vector<LoopCandidate>& earlier, const LoopClosureConfig& config) {
  std::vector<LoopCandidate> inside;
  for (LoopCandidate c : earlier) {
    c.gate_distance_sq = positionGateDistanceSq(c.T_world_candidate.translation() - T_world_current.translation(),
                                                gate_covariance_world, config);
    if (c.gate_distance_sq <= config.gate_chi2) inside.push_back(c);
  }
  std::sort(inside.begin(), inside.end(),
            [](const LoopCandidate& a, const LoopCandidate& b) { return a.gate_distance_sq < b.gate_distance_sq; });
  if (inside.size() > static_cast<std::size_t>(config.max_candidates))
    inside.resize(static_cast<std::size_t>(config.max_candidates));
  return inside;
}

LoopClosureSearch::LoopClosureSearch(LoopClosureConfig config, registration::IcpConfig icp,
                                     const registration::Registration& fine)
    : config_(config), coarse_(coarseIcp(std::move(icp), config)), fine_(fine) {}

std::optional<LoopClosure> LoopClosureSearch::search(const Eigen::Isometry3d& T_world_current,
                                                     const Eigen::Matrix3d& gate_covariance_world,
                                                     const registration::PreparedCloud& cloud,
                                                     const std::vector<LoopCandidate>& candidates,
                                                     const CloudLookup& cloud_of, const SubmapLookup& submap_of) {
  ++stats_.searches;
  const bool correlative = config_.matcher == "correlative" && submap_of;
  // The correlative search's half-width: the gate's extent, at least the
  // coarse ICP's reach, at most max_window_m.
  const double window_m =
      std::clamp(gateExtent(gate_covariance_world, config_), config_.coarse_correspondence_m, config_.max_window_m);
  std::vector<LoopClosure> fitted;
  std::vector<Eigen::Vector3d> searched;  // correlative: candidates whose window was searched
  for (const auto& candidate : candidates) {
    const Eigen::Vector3d p_world = candidate.T_world_candidate.translation();
    // A neighbour's submap inside a searched window is the same place again.
    if (correlative && std::any_of(searched.begin(), searched.end(), [&](const Eigen::Vector3d& q) {
          return (q - p_world).norm() < window_m / 2;
        }))
      continue;
    ++stats_.candidates;
    const auto target = cloud_of(candidate.id);
    std::optional<LoopClosure> closure;
    if (correlative) {
      searched.push_back(p_world);
      if (const auto guess = correlativeGuess(T_world_current, window_m, cloud, candidate, submap_of(candidate.id)))
        closure = refine(T_world_current, gate_covariance_world, cloud, candidate, *target, *guess, *guess);
    } else {
      closure = verify(T_world_current, gate_covariance_world, cloud, candidate, *target);
    }
    if (closure) fitted.push_back(std::move(*closure));
  }
  if (fitted.empty()) return std::nullopt;
  const auto best = std::max_element(fitted.begin(), fitted.end(), [](const LoopClosure& a, const LoopClosure& b) {
    return a.result.fitness < b.result.fitness;
  });
  // An alternative place (the magnets repeat every 6.26 m within a cell)
  // fitting about as well elsewhere: the place is not recognised.
  for (const auto& other : fitted)
    if (other.result.fitness >= best->result.fitness - kAmbiguityFitness &&
        constrainedOffset(*best, other.T_world_implied.translation()) > config_.coarse_correspondence_m) {
      ++stats_.rejected_ambiguous;
      return std::nullopt;
    }
  ++stats_.accepted;
  return *best;
}

std::optional<Eigen::Isometry3d> LoopClosureSearch::correlativeGuess(const Eigen::Isometry3d& T_world_current,
                                                                     double window_m,
                                                                     const registration::PreparedCloud& cloud,
                                                                     const LoopCandidate& candidate,
                                                                     const std::vector<Eigen::Vector2d>& submap_xy) {
  registration::CorrelativeMatcherConfig matcher;
  matcher.resolution_m = config_.correlative_resolution_m;
  matcher.hit_sigma_m = config_.correlative_resolution_m;
  matcher.min_score = config_.correlative_min_score;
  const registration::CorrelativeScanMatcher search(submap_xy, matcher);
  const auto match = search.match(registration::planarPoints(cloud.positions()),
                                  candidate.T_world_candidate.inverse() * T_world_current,
                                  {window_m, window_m, config_.max_rotation_deg});
  if (!match.reliable) {
    ++stats_.rejected_no_match;
    return std::nullopt;
  }
  return match.T_target_source;
}

std::optional<LoopClosure> LoopClosureSearch::verify(const Eigen::Isometry3d& T_world_current,
                                                     const Eigen::Matrix3d& gate_covariance_world,
                                                     const registration::PreparedCloud& cloud,
                                                     const LoopCandidate& candidate,
                                                     const registration::PreparedCloud& target) {
  const Eigen::Isometry3d T_hypothesis = placeHypothesis(candidate.T_world_candidate, T_world_current);
  const auto coarse = coarse_.align(cloud, target, T_hypothesis, hypothesisPrior(T_hypothesis));
  if (!coarse.ok()) {
    ++stats_.rejected_fitness;
    return std::nullopt;
  }
  // The robot was not at that keyframe's place when the fine match ends far
  // from it (the hypothesis is within half the keyframe spacing of the truth
  // for the right candidate).
  return refine(T_world_current, gate_covariance_world, cloud, candidate, target, coarse.T_target_source,
                T_hypothesis);
}

std::optional<LoopClosure> LoopClosureSearch::refine(const Eigen::Isometry3d& T_world_current,
                                                     const Eigen::Matrix3d& gate_covariance_world,
                                                     const registration::PreparedCloud& cloud,
                                                     const LoopCandidate& candidate,
                                                     const registration::PreparedCloud& target,
                                                     const Eigen::Isometry3d& T_guess,
                                                     const Eigen::Isometry3d& reference) {
  auto fine = fine_.align(cloud, target, T_guess, hypothesisPrior(reference));
  if (!fine.ok() || fine.fitness < config_.min_fitness) {
    ++stats_.rejected_fitness;
    return std::nullopt;
  }
  if ((fine.T_target_source.translation() - reference.translation()).norm() > config_.coarse_correspondence_m) {
    ++stats_.rejected_off_place;
    return std::nullopt;
  }
  // The pose the match implies for the current keyframe, against its estimate.
  const Eigen::Isometry3d T_world_implied = candidate.T_world_candidate * fine.T_target_source;
  const double gate_sq = positionGateDistanceSq(T_world_implied.translation() - T_world_current.translation(),
                                                gate_covariance_world, config_);
  const double turn_rad = Eigen::AngleAxisd(T_world_current.linear().transpose() * T_world_implied.linear()).angle();
  if (gate_sq > config_.gate_chi2 || turn_rad > config_.max_rotation_deg * kDegToRad) {
    ++stats_.rejected_gate;
    return std::nullopt;
  }
  return LoopClosure{candidate.id, std::move(fine), T_world_implied, gate_sq};
}

}  // namespace tslam::app
