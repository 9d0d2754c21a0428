#pragma once
// Keyframe neighbour search over vertex positions (nanoflann k-d tree), for
// choosing which earlier keyframes a new one is registered against.
#include <Eigen/Core>
#include <memory>
#include <unordered_set>
#include <vector>

#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct Neighbour {
  VertexId id = 0;
  double distance_m = 0.0;
};

class KeyframeIndex {
 public:
  KeyframeIndex();
  ~KeyframeIndex();
  KeyframeIndex(KeyframeIndex&&) noexcept;
  KeyframeIndex& operator=(KeyframeIndex&&) noexcept;

  // Indexes every vertex's position (call after each optimisation).
  void rebuild(const PoseGraph& graph);
  // Adds one position without rebuilding the tree; searched exhaustively
  // until the next rebuild().
  void add(VertexId id, const Eigen::Vector3d& p_world);
  std::size_t size() const;

  // The k nearest positions to p_world, nearest first, skipping `exclude`.
  std::vector<Neighbour> nearest(const Eigen::Vector3d& p_world, std::size_t k,
                                 const std::unordered_set<VertexId>& exclude = {}) const;
  // Positions within radius_m, nearest first, at most max_k, skipping `exclude`.
  std::vector<Neighbour> withinRadius(const Eigen::Vector3d& p_world, double radius_m, std::size_t max_k,
                                      const std::unordered_set<VertexId>& exclude = {}) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

}  // namespace tslam::graph
