#pragma once
// A static 3D k-d tree (nanoflann) over its own copy of a cloud's positions.
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <vector>

namespace tslam::registration {

class KdTree {
 public:
  explicit KdTree(std::vector<Eigen::Vector3f> points, std::size_t leaf_size = 10);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  std::size_t size() const noexcept;
  const std::vector<Eigen::Vector3f>& points() const noexcept;

  struct Neighbour {
    std::size_t index = 0;
    float squared_distance = 0.0f;
  };
  // The nearest point within sqrt(max_squared_distance), if any.
  bool nearestWithin(const Eigen::Vector3f& query, float max_squared_distance, Neighbour& out) const;
  // Up to k nearest points, nearest first; returns how many were found.
  std::size_t knn(const Eigen::Vector3f& query, std::size_t k, std::vector<Neighbour>& out) const;
  // Every point within `radius`, nearest first.
  std::size_t radius(const Eigen::Vector3f& query, float radius, std::vector<Neighbour>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tslam::registration
