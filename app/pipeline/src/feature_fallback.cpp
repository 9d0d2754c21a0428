// Feature registration where the guess is poor, gated against the guess.
#include "tslam/geometry/rotation.hpp"
#include "tslam/app/feature_fallback.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "tslam/registration/se3.hpp"

namespace tslam::app {

namespace {

using geometry::kDegToRad;
// Keyframe features kept (a few hundred key points each); older ones are
// recomputed when a loop closure needs them.
constexpr std::size_t kFeatureCache = 256;
// A feature match is ambiguous when ICP from the guess itself fits within
// this much fitness of it somewhere else (farther than the gate's sigma
// floor): in the simulated ring the scan pattern's key points match at zero
// axial shift and ICP fits that as well as the truth (docs/benchmarks.md).
constexpr double kAmbiguityFitness = 0.05;

// An accepted feature match, refused when ICP from the guess fits as well elsewhere.
void refuseIfAmbiguous(FallbackOutcome& outcome, const registration::RegistrationResult& from_guess,
                       const FeatureFallbackConfig& config) {
  if (outcome.verdict != FallbackVerdict::accepted || !from_guess.ok()) return;
  const double apart_m =
      registration::poseError(from_guess.T_target_source, outcome.result.T_target_source).translation_m;
  if (from_guess.fitness < outcome.result.fitness - kAmbiguityFitness || apart_m <= config.gate_sigma_floor_m) return;
  outcome.verdict = FallbackVerdict::ambiguous;
  outcome.result.failure = "ambiguous: ICP from the guess fits as well " + std::to_string(apart_m) + " m away";
}

}  // namespace

GuessUncertainty odometryUncertainty(const DegeneracyConfig& c, double path_m) {
  return {c.odom_sigma_base_m + c.odom_sigma_per_m * path_m,
          (c.odom_sigma_base_deg + c.odom_sigma_deg_per_m * path_m) * kDegToRad};
}

bool guessIsPoor(const GuessUncertainty& guess, double icp_basin_m, const FeatureFallbackConfig& config) {
  return config.basin_sigmas * guess.sigma_m > icp_basin_m;
}

double gateDistanceSquared(const Eigen::Isometry3d& T_guess, const Eigen::Isometry3d& T_candidate,
                           const GuessUncertainty& guess, const FeatureFallbackConfig& config) {
  return registration::guessDistanceSquared(T_guess, T_candidate, std::max(guess.sigma_m, config.gate_sigma_floor_m),
                                            std::max(guess.sigma_rad, config.gate_sigma_floor_deg * kDegToRad));
}

const char* toString(FallbackVerdict verdict) noexcept {
  switch (verdict) {
    case FallbackVerdict::accepted: return "accepted";
    case FallbackVerdict::unreliable: return "unreliable";
    case FallbackVerdict::aliased: return "aliased";
    case FallbackVerdict::ambiguous: return "ambiguous";
  }
  return "unknown";
}

FallbackOutcome judgeFeatureAlignment(const registration::FeatureAlignment& alignment,
                                      const Eigen::Isometry3d& T_target_source_guess, const GuessUncertainty& guess,
                                      const FeatureFallbackConfig& config) {
  FallbackOutcome outcome;
  outcome.result = alignment.refined;
  if (!alignment.refined.ok()) return outcome;
  outcome.gate_distance_sq =
      gateDistanceSquared(T_target_source_guess, alignment.refined.T_target_source, guess, config);
  outcome.verdict = outcome.gate_distance_sq <= config.gate_chi2 ? FallbackVerdict::accepted : FallbackVerdict::aliased;
  return outcome;
}

FeatureFallback::FeatureFallback(FeatureFallbackConfig config, registration::FeatureConfig features,
                                 registration::IcpConfig icp)
    : config_(config), registration_(std::move(features), icp), icp_(icp) {}

const registration::FeatureCloud& FeatureFallback::features(graph::VertexId id,
                                                            const registration::PreparedCloud& cloud) {
  if (const auto it = features_.find(id); it != features_.end()) return it->second;
  if (features_.size() >= kFeatureCache) features_.erase(features_.begin());
  return features_.emplace(id, registration::computeFeatures(cloud, registration_.config())).first->second;
}

FallbackOutcome FeatureFallback::align(graph::VertexId source_id, const registration::PreparedCloud& source,
                                       graph::VertexId target_id, const registration::PreparedCloud& target,
                                       const Eigen::Isometry3d& T_target_source_guess, const GuessUncertainty& guess,
                                       const std::optional<registration::MotionPrior>& prior, bool poor_guess) {
  ++stats_.tries;
  stats_.poor_guess += poor_guess;
  // Copies: the second lookup may evict the first.
  const registration::FeatureCloud source_features = features(source_id, source);
  const registration::FeatureCloud& target_features = features(target_id, target);
  const auto alignment = registration_.alignFeatures(source, source_features, target, target_features, prior);
  FallbackOutcome outcome = judgeFeatureAlignment(alignment, T_target_source_guess, guess, config_);
  if (outcome.verdict == FallbackVerdict::accepted)
    refuseIfAmbiguous(outcome, icp_.align(source, target, T_target_source_guess, prior), config_);
  switch (outcome.verdict) {
    case FallbackVerdict::accepted: ++stats_.accepted; break;
    case FallbackVerdict::unreliable: ++stats_.unreliable; break;
    case FallbackVerdict::aliased: ++stats_.rejected_aliased; break;
    case FallbackVerdict::ambiguous: ++stats_.rejected_ambiguous; break;
  }
  return outcome;
}

}  // namespace tslam::app
