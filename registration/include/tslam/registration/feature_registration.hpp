#pragma once
// Descriptor-based registration, for matches without a usable initial guess
// (relocalisation, a loop closure after large drift, the end of a long
// degenerate stretch): ISS key points, persistent FPFH descriptors, mutual
// nearest neighbours in descriptor space, a robust rigid fit, then our ICP
// from that fit. It ignores the guess.
//
// Robust estimation: RANSAC over minimal 3-correspondence samples, drawn from
// the correspondences' pairwise edge-length consistency graph (two
// correspondences are consistent when the distance between their source
// points and between their target points agree within edge_tolerance_m).
// The second sample is drawn among the first's consistent neighbours and the
// third among both's, so a sample is rigid-consistent before any fit is
// made: with 95% outliers, uniform triples are all-inlier once in ~8000
// draws; graph-guided triples far more often, at the cost of one O(n^2) pass
// to build the graph. A max-clique search (TEASER) over the same graph was
// not chosen: it is exact but its worst case is exponential, and in a tunnel
// the repeated lattice makes large aliased cliques; RANSAC's ranking by
// inlier count plus the runner-up test below handles those the same way.
//
// "No reliable match" instead of a wrong one: too few inliers, a too small
// inlier ratio, or an ambiguous best (a hypothesis far from the best,
// e.g. one lattice period away, with nearly as many inliers: confidence =
// 1 - runner_up_inliers / inliers), or an ICP refinement that fails,
// overlaps too little or is degenerate. An ambiguous best is not given up
// at once: both hypotheses are refined by ICP on the dense clouds; when both
// converge to one pose they were one basin (at the sparse key points a
// runner-up well apart from the best can still be), otherwise the one whose refined
// fitness beats the other's by a margin is kept (a few dozen key point
// inliers tie where thousands of dense points do not).
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "tslam/registration/feature_matching.hpp"
#include "tslam/registration/fpfh.hpp"
#include "tslam/registration/icp.hpp"
#include "tslam/registration/iss_keypoints.hpp"
#include "tslam/registration/registration.hpp"

namespace tslam::registration {

struct RansacConfig {
  int iterations = 4000;           // hypotheses drawn (no early stop: the runner-up needs them)
  double inlier_distance_m = 0.6;  // a correspondence within this of the hypothesis is an inlier
  double edge_tolerance_m = 0.3;   // edge lengths agreeing within this are consistent
  double min_edge_m = 1.0;         // samples whose points are closer than this are not drawn
  // A hypothesis counts as different from the best (a runner-up) when it is
  // this far from it in translation or rotation.
  double distinct_translation_m = 2.0;
  double distinct_rotation_deg = 10.0;
  std::uint64_t seed = 1;  // same seed, same inputs: same result
};

struct FeatureConfig {
  IssConfig iss;
  FpfhConfig fpfh;
  PersistenceConfig persistence;
  // Keep only mutual nearest neighbours. Off by default: in a scene of
  // similar corners a key point's true partner is often not the one whose
  // nearest it is in return, so mutual matching leaves too few inliers; the
  // graph-guided RANSAC copes with the extra outliers of forward matching
  // (docs/benchmarks-history.md, Feature registration).
  bool mutual = false;
  RansacConfig ransac;
  // Reliability gates (see the header comment).
  int min_inliers = 10;
  double min_inlier_ratio = 0.02;  // inliers / correspondences
  double min_confidence = 0.3;     // 1 - runner_up / inliers
  // Below min_confidence the dense refinement decides: the refined fitness
  // of one hypothesis must exceed the other's by this much.
  double ambiguity_fitness_margin = 0.05;
  // After the ICP refinement: at least this fraction of the source points
  // must have a correspondence.
  double min_refined_fitness = 0.3;
  // ...and no degenerate direction: along one the ICP cannot check the
  // feature fit (in the simulated ring, sensor-fixed scan-pattern key points
  // matched at zero axial shift and ICP kept it; docs/benchmarks.md).
  bool reject_degenerate = true;
  bool refine = true;  // run our ICP from the coarse fit (align() always does unless false)
};

// What is computed once per cloud (a keyframe's features can be kept and
// matched against any number of others).
struct FeatureCloud {
  std::vector<Eigen::Vector3f> positions;  // key point positions, cloud frame
  std::vector<FpfhDescriptor> descriptors;
  std::size_t keypoints_detected = 0;  // ISS key points before the persistence filter
  double compute_ms = 0.0;
};

// ISS + persistent FPFH of a prepared cloud. Throws std::invalid_argument for
// a non-finite position (naming the point) or an invalid configuration.
FeatureCloud computeFeatures(const PreparedCloud& cloud, const FeatureConfig& config);

// The coarse, guess-free estimate of T_target_source from two feature clouds.
struct FeatureMatch {
  bool reliable = false;
  std::string failure;  // why not reliable; empty when reliable
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  std::size_t correspondences = 0;  // descriptor matches
  std::size_t inliers = 0;          // of the best hypothesis, after its least-squares refit
  double inlier_ratio = 0.0;        // inliers / correspondences
  // The best hypothesis distinct from T_target_source (an aliased one in a
  // repetitive tunnel), and its inlier count; 0 if none was drawn.
  Eigen::Isometry3d T_runner_up = Eigen::Isometry3d::Identity();
  std::size_t runner_up_inliers = 0;
  double confidence = 0.0;  // 1 - runner_up_inliers / inliers, in [0, 1]
  bool ambiguous = false;   // unreliable only because confidence < min_confidence
  double match_ms = 0.0;    // descriptor matching + robust estimation
};

FeatureMatch matchFeatures(const FeatureCloud& source, const FeatureCloud& target, const FeatureConfig& config);

// The gate a guess-free match must pass before it replaces a guess with
// isotropic standard deviations sigma_m / sigma_rad: the squared Mahalanobis
// distance of T_candidate from T_guess (the translation and rotation angle of
// T_guess^-1 * T_candidate). An aliased match, a lattice period off, is far
// outside it unless the guess is that uncertain.
double guessDistanceSquared(const Eigen::Isometry3d& T_guess, const Eigen::Isometry3d& T_candidate, double sigma_m,
                            double sigma_rad);

// The coarse match and, when it is reliable, the ICP refinement from it.
struct FeatureAlignment {
  FeatureMatch coarse;
  RegistrationResult refined;  // failure set ("no reliable match: ...") when not reliable
  // The coarse match was ambiguous and the dense refinement settled it...
  bool settled_by_refinement = false;
  // ...in favour of T_runner_up (the refined pose is then the runner-up's).
  bool runner_up_chosen = false;
};

class FeatureRegistration final : public Registration {
 public:
  explicit FeatureRegistration(FeatureConfig config = {}, IcpConfig icp = {});
  std::string name() const override { return "feature"; }
  // The guess is ignored (that is the point); the prior goes to the ICP
  // refinement. Features of both clouds are computed on every call: keep
  // FeatureClouds and call alignFeatures() to compute each once.
  RegistrationResult align(const PreparedCloud& source, const PreparedCloud& target,
                           const Eigen::Isometry3d& T_target_source_guess,
                           const std::optional<MotionPrior>& prior = std::nullopt) const override;
  FeatureAlignment alignFeatures(const PreparedCloud& source, const FeatureCloud& source_features,
                                 const PreparedCloud& target, const FeatureCloud& target_features,
                                 const std::optional<MotionPrior>& prior = std::nullopt) const;
  const FeatureConfig& config() const noexcept { return config_; }

 private:
  // An ambiguous coarse match: both hypotheses refined, the clearly better kept.
  FeatureAlignment settleByRefinement(const PreparedCloud& source, const PreparedCloud& target,
                                      const std::optional<MotionPrior>& prior, FeatureAlignment out) const;
  // Sets the failure of a refinement that failed, overlaps too little or is degenerate.
  void checkRefined(RegistrationResult& refined) const;

  FeatureConfig config_;
  IcpRegistration icp_;
};

}  // namespace tslam::registration
