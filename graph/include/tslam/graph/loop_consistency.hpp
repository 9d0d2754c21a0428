#pragma once
// Pairwise consistency of loop closures (after Mangelson et al. 2018, "PCM"):
// two closures a (i_a -> j_a) and b (i_b -> j_b) and the odometry chain
// between their ends form a cycle, i_a -> j_a -> j_b and i_a -> i_b -> j_b,
// whose two sides must agree within the doubt of the closures and of the
// chain over the path between the ends. A false closure (a corridor that
// looks like another) disagrees with the true ones near it in time; the
// closures are kept that agree with each other (the closure with the most
// disagreements removed first, until none disagree: a greedy maximum
// consistent set), the others are switched off (KernelType::kOff). The robust
// kernel (DCS) then handles what slips through.
// Docs: docs/pipeline.md, "False loop closures".
#include <cstddef>
#include <vector>

#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct ConsistencyConfig {
  // Each closure's own doubt (not its information matrix: ICP's sigma from
  // the residuals is centimetres and optimistic across a loop, and nothing in
  // its degenerate directions).
  double closure_sigma_m = 0.10;
  double closure_sigma_deg = 0.5;
  // The odometry chain's doubt over d metres of path between two closures'
  // ends, as a random walk of the scan-matched increments: translation
  // sigma * sqrt(d), heading sigma_deg * sqrt(d), which also grows sideways
  // (variance k^2 d^3 / 3). 2 cm and 0.1 deg per sqrt(m): 0.2 m, 1 deg and
  // 1 m sideways over 100 m.
  double chain_sigma_per_sqrt_m = 0.02;
  double chain_sigma_deg_per_sqrt_m = 0.1;
  // ...plus a systematic heading drift (a biased scan matcher, a wrong wheel
  // base), sideways k d^2 / 2: over long spans the chain may be off by
  // metres, and a true closure that corrects such a drift must not be
  // refused for disagreeing with one before it.
  double chain_drift_deg_per_m = 0.05;
  // Closures whose ends are farther apart along the chain than this are not
  // compared: the chain's own drift there would hide any disagreement.
  double max_span_m = 100.0;
  double gate_sigmas = 3.0;  // disagreement beyond this many sigmas (translation or rotation)
};

// A pose along the odometry chain and the path length there, with the
// chain's component (vertices not joined by odometry are not compared).
struct ChainPose {
  Eigen::Isometry3d T_chain_vertex = Eigen::Isometry3d::Identity();
  double path_m = 0.0;
  int component = 0;
};

struct ConsistencyResult {
  std::vector<std::size_t> rejected;  // indices into the closures given, ascending
  std::size_t pairs_compared = 0;
  std::size_t pairs_inconsistent = 0;
};

// Whether closures a and b agree, given the chain poses of their four ends.
bool closuresAgree(const Edge& a, const Edge& b, const ChainPose& from_a, const ChainPose& to_a,
                   const ChainPose& from_b, const ChainPose& to_b, const ConsistencyConfig& config);

// The closures to refuse, each closure's ends looked up in `chain` by
// vertex index (graph.vertexIndex order); closures whose ends have no chain
// pose are kept.
ConsistencyResult inconsistentClosures(const std::vector<Edge>& closures, const std::vector<ChainPose>& chain,
                                       const std::vector<std::size_t>& from_index,
                                       const std::vector<std::size_t>& to_index, const ConsistencyConfig& config);

// The odometry chain of `graph`: its EdgeKind::kOdometry edges composed in
// insertion order from each component's first vertex (by vertex index; a
// vertex no odometry edge reaches starts a component of its own).
std::vector<ChainPose> odometryChain(const PoseGraph& graph);

// On the graph: its EdgeKind::kLoopClosure edges that are not already off
// checked against each other over its odometry chain; the refused ones get
// KernelType::kOff. Returns what was refused (indices into graph.edges()).
ConsistencyResult switchOffInconsistentLoopClosures(PoseGraph& graph, const ConsistencyConfig& config);

// LM with DCS graduated (as GNC graduates its non-convexity): every DCS edge's
// Phi first times 100, then 10, then as configured, each stage warm-started
// from the last. From a drifted start a true closure's chi2 is in the
// hundreds and DCS at its own Phi would all but ignore it (weight
// (2 Phi / (Phi + chi2))^2: 2e-5 at chi2 400); at 100 Phi it pulls, while a
// closure metres off (chi2 ~ 1e4 and more) still does not. Without DCS edges
// this is one optimize(). Returns the last stage's summary.
OptimizeSummary optimizeGraduated(PoseGraph& graph, const LmOptions& options);

}  // namespace tslam::graph
