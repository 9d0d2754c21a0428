#pragma once
// A cloud ready to be registered: sampled points with normals and planarity,
// and a k-d tree over them. Built once per keyframe (explicitly, and timed)
// and then reused as source or target of any number of registrations.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "tslam/registration/filters.hpp"
#include "tslam/registration/kdtree.hpp"
#include "tslam/registration/point_cloud.hpp"

namespace tslam::registration {

struct NormalConfig {
  int k_neighbours = 15;   // PCA over this many nearest neighbours (with the point itself)...
  double radius_m = 0.0;   // ...or, if > 0, over the neighbours within this radius (at most k_neighbours)
  int min_neighbours = 5;  // fewer neighbours: no normal, planarity 0 (never matched as target)
  Eigen::Vector3f viewpoint{0.0f, 0.0f, 0.0f};  // normals are flipped to face this point (the sensor)
  int threads = 1;                              // worker threads; the result does not depend on it
  // A planar scanner's cloud (all points in the x-y plane of the cloud's
  // frame): a 3D neighbourhood covariance is then degenerate (zero along z,
  // so every wall "normal" would be the z axis). Planar fits the line of the
  // neighbours in x-y instead: the normal is in the plane, across the wall,
  // and planarity is the straightness (l_max - l_min) / l_max of the 2D
  // covariance (1 on a straight wall, 0 on a round blob).
  bool planar = false;
};

struct PrepareTiming {
  double sampling_ms = 0.0;  // range/floor/voxel/random filters (0 when given an already sampled cloud)
  double normals_ms = 0.0;   // neighbour search + PCA
  double tree_ms = 0.0;      // k-d tree build
  double totalMs() const noexcept { return sampling_ms + normals_ms + tree_ms; }
};

class PreparedCloud {
 public:
  // Builds tree and normals over an already sampled cloud.
  static PreparedCloud build(PointCloud sampled, const NormalConfig& normals);
  // Samples a raw scan, then builds tree and normals.
  static PreparedCloud build(const PointCloud& raw, const SamplingConfig& sampling, const NormalConfig& normals);

  // The sampled points; normals() always has one entry per point (zero where
  // a point had too few neighbours).
  const PointCloud& cloud() const noexcept { return cloud_; }
  const std::vector<Eigen::Vector3f>& positions() const noexcept { return cloud_.positions; }
  const std::vector<Eigen::Vector3f>& normals() const noexcept { return cloud_.normals; }
  // Per point (l1 - l2) / l0 of the neighbourhood covariance eigenvalues
  // l0 >= l1 >= l2, in [0, 1]: 1 on a perfect plane, 0 on a line.
  const std::vector<float>& planarity() const noexcept { return planarity_; }
  const KdTree& tree() const noexcept { return *tree_; }
  std::size_t size() const noexcept { return cloud_.size(); }
  const PrepareTiming& timing() const noexcept { return timing_; }

 private:
  PreparedCloud() = default;
  PointCloud cloud_;
  std::vector<float> planarity_;
  std::unique_ptr<KdTree> tree_;
  PrepareTiming timing_;
};

}  // namespace tslam::registration
