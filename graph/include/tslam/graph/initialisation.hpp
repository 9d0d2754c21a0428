#pragma once
// Initial estimates that do not need a good one to start from.
#include <string>
#include <vector>

#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct SpanningTreeReport {
  std::size_t composed = 0;  // vertices whose estimate was composed from edges
  std::size_t roots = 0;     // components with no known vertex, rooted at identity
};

// Gives every vertex with known[index] == false an estimate by composing
// edges along a spanning tree from the known ones, preferring odometry
// edges (consecutive ids, or EdgeKind::kOdometry) over loop closures.
// known is indexed like graph.vertices(); an empty vector means none known.
SpanningTreeReport composeSpanningTree(PoseGraph& graph, std::vector<bool> known = {});

// Chordal relaxation (Carlone et al., ICRA 2015, "Initialization techniques
// for 3D SLAM"): rotations by linear least squares on R_j = R_i R_ij with
// SE-Sync's isotropic weights, projected onto SO(3); then translations by
// linear least squares with the rotations held. Fixed vertices keep their
// estimate; a component without one is anchored at its first vertex.
void chordalInitialise(PoseGraph& graph);

// The batch solve that does not depend on the caller's start: LM from the
// chordal relaxation, and LM from the graph's own estimate too when that
// estimate already costs less than the chordal start's minimum (LM only
// descends, so that run ends lower still). The graph keeps the lower of the
// two minima (robust cost, i.e. chi2 without kernels). From a file's
// odometry-composed estimate the chordal start avoids the local minima
// (torus3D: chi2 14,575 instead of 19,972) and needs fewer iterations.
struct BestStartSummary {
  OptimizeSummary summary;    // of the solve that was kept
  std::string start;          // "chordal" or "given" (the graph's estimate)
  int solves = 0;             // LM runs: 1 or 2
  double chordal_cost = 0.0;  // minimum reached from the chordal start (inf if the relaxation failed)
  double given_initial_cost = 0.0;
  double chordal_ms = 0.0;  // the relaxation's wall time (included in summary.solve_ms)
};
BestStartSummary optimizeFromBestStart(PoseGraph& graph, const LmOptions& options = {});

}  // namespace tslam::graph
