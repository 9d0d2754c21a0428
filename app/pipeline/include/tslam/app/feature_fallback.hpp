#pragma once
// Feature registration where ICP's guess is poor: ISS + FPFH + RANSAC, then
// ICP from that fit, and a gate against the guess so that an aliased
// solution (the tunnel repeats every 32 m) is not taken for a match.
//
// "Poor" is decided from what the pipeline knows about the guess: its
// standard deviation from the odometry model over the path it spans (since
// the last anchor on both sides), against ICP's correspondence distance; or
// ICP from the guess failed or was rejected. The gate is a Mahalanobis
// distance of the refined result from the guess with that same uncertainty;
// a match that passes it is still refused as ambiguous when ICP from the
// guess itself fits (nearly) as well somewhere else.
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>

#include "tslam/app/pipeline_config.hpp"
#include "tslam/graph/pose_graph.hpp"
#include "tslam/registration/feature_registration.hpp"

namespace tslam::app {

// Isotropic standard deviations of a relative-pose guess.
struct GuessUncertainty {
  double sigma_m = 0.0;
  double sigma_rad = 0.0;
};

// The odometry model's uncertainty over `path_m` of travel (degeneracy.odom_sigma_*).
GuessUncertainty odometryUncertainty(const DegeneracyConfig& config, double path_m);

// Whether the guess is outside ICP's basin: basin_sigmas * sigma_m > icp_basin_m.
bool guessIsPoor(const GuessUncertainty& guess, double icp_basin_m, const FeatureFallbackConfig& config);

// Squared Mahalanobis distance of T_candidate from T_guess (both
// T_target_source): the translation and rotation angle of
// T_guess^-1 * T_candidate over the guess's sigmas, each floored by the
// config's gate_sigma_floor_*.
double gateDistanceSquared(const Eigen::Isometry3d& T_guess, const Eigen::Isometry3d& T_candidate,
                           const GuessUncertainty& guess, const FeatureFallbackConfig& config);

enum class FallbackVerdict { accepted, unreliable, aliased, ambiguous };
const char* toString(FallbackVerdict verdict) noexcept;

struct FallbackOutcome {
  FallbackVerdict verdict = FallbackVerdict::unreliable;
  registration::RegistrationResult result;  // the refined match (failure set when unreliable)
  double gate_distance_sq = 0.0;            // of the refined match; 0 when unreliable
};

// The gate on a finished feature alignment: unreliable when the feature
// method said so, aliased when its refined result is outside the gate.
FallbackOutcome judgeFeatureAlignment(const registration::FeatureAlignment& alignment,
                                      const Eigen::Isometry3d& T_target_source_guess, const GuessUncertainty& guess,
                                      const FeatureFallbackConfig& config);

struct FeatureFallbackStats {
  std::uint64_t tries = 0;             // feature registrations run
  std::uint64_t accepted = 0;          // reliable and within the gate: used
  std::uint64_t unreliable = 0;        // "no reliable match"
  std::uint64_t rejected_aliased = 0;  // reliable, but outside the gate
  // Inside the gate, but ICP from the guess fits as well elsewhere (the
  // simulated ring's zero-axial-shift matches).
  std::uint64_t rejected_ambiguous = 0;
  std::uint64_t poor_guess = 0;  // tries because the guess was poor (the rest: ICP was rejected)
};

class FeatureFallback {
 public:
  FeatureFallback(FeatureFallbackConfig config, registration::FeatureConfig features, registration::IcpConfig icp);

  // Registers keyframe source onto keyframe target with features (each
  // keyframe's computed once and kept), the prior going to the ICP
  // refinement, and gates the result against the guess.
  FallbackOutcome align(graph::VertexId source_id, const registration::PreparedCloud& source, graph::VertexId target_id,
                        const registration::PreparedCloud& target, const Eigen::Isometry3d& T_target_source_guess,
                        const GuessUncertainty& guess, const std::optional<registration::MotionPrior>& prior,
                        bool poor_guess);
  const FeatureFallbackConfig& config() const noexcept { return config_; }
  const FeatureFallbackStats& stats() const noexcept { return stats_; }

 private:
  const registration::FeatureCloud& features(graph::VertexId id, const registration::PreparedCloud& cloud);

  FeatureFallbackConfig config_;
  registration::FeatureRegistration registration_;
  registration::IcpRegistration icp_;                               // from the guess, for the ambiguity check
  std::map<graph::VertexId, registration::FeatureCloud> features_;  // the most recent kFeatureCache keyframes
  FeatureFallbackStats stats_;
};

}  // namespace tslam::app
