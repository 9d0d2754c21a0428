#pragma once
// What optimize() keeps between calls: the block ordering, the sparsity
// pattern of the normal equations and the symbolic Cholesky analysis.
#include <vector>

#include "block_system.hpp"
#include "sparse_cholesky.hpp"
#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct PoseGraph::SolverCache {
  // Structure the cache was built for (vertices, edges, priors are append-only).
  std::size_t vertices = 0, edges = 0, priors = 0, attitude_priors = 0;
  std::size_t vertices_at_full_ordering = 0;
  std::vector<int> position;                 // block position of each vertex index; -1: held fixed
  std::vector<VertexId> gauge_fixed;         // vertices fixed to remove the gauge freedom
  std::vector<int> edge_i, edge_j, prior_v, attitude_v;  // vertex indices of each measurement
  std::vector<detail::BlockSlot> edge_ii, edge_jj, edge_ij, prior_jj, attitude_jj;
  detail::BlockSystem system;
  detail::SparseCholesky cholesky;
  bool analysed = false;
};

}  // namespace tslam::graph
