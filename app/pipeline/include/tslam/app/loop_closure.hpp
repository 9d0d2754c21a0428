#pragma once
// Loop closure where the graph has drifted beyond its position neighbours'
// reach: the ring's return to the start after a lap, 480 m after the last
// door, ~10 m off. The neighbour step (pipeline step 8) then finds only the
// recent track, and ICP from the graph's guess could not bridge the error
// anyway. Here the earlier keyframes are searched within the current
// keyframe's own uncertainty (the graph's marginal covariance), each one
// registered from a place hypothesis ("the robot stands where that keyframe
// stood", the graph's relative rotation) with a coarse ICP wide enough for
// the keyframe spacing, and the result is kept only inside the same gate.
// For planar scans after large drift (matcher "correlative") the candidate's
// submap is searched instead, by correlative scan matching over a window as
// wide as the gate, and the match refined by the fine ICP.
// Docs: docs/pipeline.md, "Loop closure beyond the neighbours".
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "tslam/app/pipeline_config.hpp"
#include "tslam/graph/pose_graph.hpp"
#include "tslam/registration/correlative_matcher.hpp"
#include "tslam/registration/icp.hpp"
#include "tslam/registration/registration.hpp"

namespace tslam::app {

// The gate's position covariance (world axes) of a keyframe at
// T_world_robot, `travel_since_anchor_m` after the start or the last anchor,
// whose marginal position covariance in the graph is marginal_world:
// config.covariance_scale * marginal_world + the drift model (robot frame:
// along/vertical drift_along_per_m * d, across drift_heading * d^2 / 2).
Eigen::Matrix3d gateCovariance(const Eigen::Matrix3d& marginal_world, const Eigen::Isometry3d& T_world_robot,
                               double travel_since_anchor_m, const LoopClosureConfig& config);

// Squared Mahalanobis distance of a world position offset under the gate's
// covariance, each direction's variance floored at config.sigma_floor_m^2.
double positionGateDistanceSq(const Eigen::Vector3d& offset_world, const Eigen::Matrix3d& gate_covariance_world,
                              const LoopClosureConfig& config);

// Whether the uncertainty is too large for the neighbour step: the gate's
// extent in the weakest direction exceeds ICP's basin.
bool beyondNeighbourReach(const Eigen::Matrix3d& gate_covariance_world, double icp_basin_m,
                          const LoopClosureConfig& config);

// The gate's extent in its widest direction: sqrt(gate_chi2) times its
// largest sigma (metres).
double gateExtent(const Eigen::Matrix3d& gate_covariance_world, const LoopClosureConfig& config);

struct LoopCandidate {
  graph::VertexId id = 0;
  Eigen::Isometry3d T_world_candidate = Eigen::Isometry3d::Identity();
  double gate_distance_sq = 0.0;
};

// The earlier keyframes whose position is inside the gate around
// T_world_current, nearest (Mahalanobis) first, at most config.max_candidates.
std::vector<LoopCandidate> gateCandidates(const Eigen::Isometry3d& T_world_current,
                                          const Eigen::Matrix3d& gate_covariance_world,
                                          const std::vector<LoopCandidate>& earlier, const LoopClosureConfig& config);

struct LoopClosure {
  graph::VertexId target = 0;               // the earlier keyframe
  registration::RegistrationResult result;  // T_target_source: current keyframe in the earlier one's frame
  Eigen::Isometry3d T_world_implied = Eigen::Isometry3d::Identity();  // the current keyframe's pose it implies
  double gate_distance_sq = 0.0;                                      // of the pose it implies for the current keyframe
};

struct LoopClosureStats {
  std::uint64_t searches = 0;             // keyframes searched (uncertainty beyond the neighbours' reach)
  std::uint64_t candidates = 0;           // earlier keyframes inside the gate, registered
  std::uint64_t accepted = 0;             // closures added to the graph
  std::uint64_t rejected_fitness = 0;     // registration failed or fitted poorly
  std::uint64_t rejected_off_place = 0;   // fitted farther from its hypothesis than coarse_correspondence_m
  std::uint64_t rejected_gate = 0;        // fitted, but implies a pose outside the gate (an alias)
  std::uint64_t rejected_ambiguous = 0;   // searches refused: another place fitted as well
  std::uint64_t rejected_no_match = 0;    // correlative: nothing in the window reached its minimum score
  std::uint64_t covariance_failures = 0;  // the graph's marginal covariance could not be computed
};

using CloudLookup = std::function<std::shared_ptr<const registration::PreparedCloud>(graph::VertexId)>;
// A candidate's submap for the correlative matcher: the x-y of its own and
// its path neighbours' points, in its frame.
using SubmapLookup = std::function<std::vector<Eigen::Vector2d>(graph::VertexId)>;

class LoopClosureSearch {
 public:
  // `fine` is the pipeline's registration (survey ICP); the coarse stage is
  // the same ICP with config.coarse_correspondence_m.
  LoopClosureSearch(LoopClosureConfig config, registration::IcpConfig icp, const registration::Registration& fine);

  // Registers `cloud` (the current keyframe, estimated at T_world_current
  // with the gate covariance gate_covariance_world) against each candidate and
  // returns the best fitting closure inside the gate, unless another
  // candidate fits as well at another place (in the directions it constrains).
  // With config.matcher "correlative" each candidate's submap (submap_of) is
  // searched first, and a candidate inside an earlier one's window is skipped.
  std::optional<LoopClosure> search(const Eigen::Isometry3d& T_world_current,
                                    const Eigen::Matrix3d& gate_covariance_world,
                                    const registration::PreparedCloud& cloud,
                                    const std::vector<LoopCandidate>& candidates, const CloudLookup& cloud_of,
                                    const SubmapLookup& submap_of = {});

  void countCovarianceFailure() { ++stats_.covariance_failures; }
  const LoopClosureConfig& config() const noexcept { return config_; }
  const LoopClosureStats& stats() const noexcept { return stats_; }

 private:
  std::optional<LoopClosure> verify(const Eigen::Isometry3d& T_world_current,
                                    const Eigen::Matrix3d& gate_covariance_world,
                                    const registration::PreparedCloud& cloud, const LoopCandidate& candidate,
                                    const registration::PreparedCloud& target);
  // The correlative matcher's pose of the current keyframe in the candidate's
  // frame, searched over window_m around the graph's guess; nullopt: no
  // reliable match.
  std::optional<Eigen::Isometry3d> correlativeGuess(const Eigen::Isometry3d& T_world_current, double window_m,
                                                    const registration::PreparedCloud& cloud,
                                                    const LoopCandidate& candidate,
                                                    const std::vector<Eigen::Vector2d>& submap_xy);
  // The fine ICP from T_guess (held by `prior` where the clouds do not
  // constrain it); refused when it moved more than coarse_correspondence_m
  // from `reference` (the place hypothesis, or the correlative match), or
  // implies a pose outside the gate.
  std::optional<LoopClosure> refine(const Eigen::Isometry3d& T_world_current,
                                    const Eigen::Matrix3d& gate_covariance_world,
                                    const registration::PreparedCloud& cloud, const LoopCandidate& candidate,
                                    const registration::PreparedCloud& target, const Eigen::Isometry3d& T_guess,
                                    const Eigen::Isometry3d& reference);

  LoopClosureConfig config_;
  registration::IcpRegistration coarse_;
  const registration::Registration& fine_;
  LoopClosureStats stats_;
};

}  // namespace tslam::app
