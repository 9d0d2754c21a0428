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

}  // namespace tslam::graph
