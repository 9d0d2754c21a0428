#pragma once
// Whether the graph's edges tell the truth about themselves: each edge's
// error against the ground truth, normalised by the information it claims
// (NEES, e^T Omega e in g2o's convention), averaged per kind of edge. An
// honest edge's NEES averages its information's rank (6, or fewer where a
// degenerate direction carries none); well above it the edge is
// overconfident, well below it underconfident.
#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "tslam/graph/pose_graph.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::app::eval {

struct EdgeConsistency {
  std::size_t edges = 0;
  double mean_nees = 0.0;
  double mean_rank = 0.0;  // of the edges' information matrices
  // mean_nees / mean_rank: 1 when the claimed covariance is the error's.
  double ratio() const noexcept { return mean_rank > 0.0 ? mean_nees / mean_rank : 0.0; }
};

// Per kind ("sms" for odometry edges, "neighbour", "loop"), over the edges of
// `graph`; `stamp_of` gives each vertex's time (none: the edge is not
// scored, e.g. a resumed survey's earlier segment), `T_world_robot_true` the
// truth then.
std::map<std::string, EdgeConsistency> edgeConsistency(
    const graph::PoseGraph& graph, const std::function<std::optional<hal::Time>(graph::VertexId)>& stamp_of,
    const std::function<Eigen::Isometry3d(hal::Time)>& T_world_robot_true);

}  // namespace tslam::app::eval
