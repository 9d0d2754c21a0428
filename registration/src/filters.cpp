#include "tslam/registration/filters.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <unordered_map>

namespace tslam::registration {

namespace {

std::vector<std::size_t> allIndices(std::size_t n) {
  std::vector<std::size_t> indices(n);
  std::iota(indices.begin(), indices.end(), std::size_t{0});
  return indices;
}

// Plane through three points, normal oriented up; none if degenerate.
std::optional<Eigen::Vector4d> planeThrough(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                            const Eigen::Vector3f& c) {
  Eigen::Vector3d n = (b - a).cast<double>().cross((c - a).cast<double>());
  if (n.norm() < 1e-9) return std::nullopt;
  n.normalize();
  if (n.z() < 0) n = -n;
  Eigen::Vector4d plane;
  plane << n, -n.dot(a.cast<double>());
  return plane;
}

std::vector<std::size_t> planeInliers(const PointCloud& cloud, const Eigen::Vector4d& plane, double distance_m) {
  std::vector<std::size_t> inliers;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (std::abs(plane.head<3>().dot(cloud.positions[i].cast<double>()) + plane[3]) <= distance_m) inliers.push_back(i);
  return inliers;
}

bool acceptableFloor(const Eigen::Vector4d& plane, const FloorConfig& config) {
  const double cos_tilt = std::cos(config.max_tilt_deg * M_PI / 180.0);
  // Height of the sensor (origin) above the plane is d for an upward normal.
  return plane.z() >= cos_tilt && plane[3] >= config.min_sensor_height_m;
}

struct VoxelKey {
  std::int64_t x, y, z;
  bool operator==(const VoxelKey&) const = default;
};

struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const noexcept {
    return static_cast<std::size_t>(k.x * 73856093LL ^ k.y * 19349669LL ^ k.z * 83492791LL);
  }
};

struct Voxel {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
};

}  // namespace

PointCloud rangeFilter(const PointCloud& cloud, double near_m, double far_m) {
  std::vector<std::size_t> kept;
  kept.reserve(cloud.size());
  const double near2 = near_m * near_m, far2 = far_m * far_m;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double r2 = cloud.positions[i].cast<double>().squaredNorm();
    if (r2 >= near2 && r2 <= far2) kept.push_back(i);
  }
  return cloud.select(kept);
}

FloorRemoval removeFloor(const PointCloud& cloud, const FloorConfig& config, std::uint64_t seed) {
  FloorRemoval out;
  if (cloud.size() < 3) {
    out.remaining = cloud;
    return out;
  }
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, cloud.size() - 1);
  std::vector<std::size_t> best_inliers;
  for (int it = 0; it < config.ransac_iterations; ++it) {
    const auto plane = planeThrough(cloud.positions[pick(rng)], cloud.positions[pick(rng)], cloud.positions[pick(rng)]);
    if (!plane || !acceptableFloor(*plane, config)) continue;
    auto inliers = planeInliers(cloud, *plane, config.distance_m);
    if (inliers.size() > best_inliers.size()) {
      best_inliers = std::move(inliers);
      out.plane = plane;
    }
  }
  std::vector<bool> is_floor(cloud.size(), false);
  for (std::size_t i : best_inliers) is_floor[i] = true;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (!is_floor[i]) kept.push_back(i);
  out.remaining = cloud.select(kept);
  out.removed = best_inliers.size();
  return out;
}

PointCloud voxelDownsample(const PointCloud& cloud, double voxel_m) {
  if (!(voxel_m > 0.0)) throw std::invalid_argument("voxelDownsample: voxel size must be > 0");
  std::unordered_map<VoxelKey, std::size_t, VoxelKeyHash> slot_of;
  std::vector<Voxel> voxels;
  std::vector<std::size_t> slot(cloud.size());
  slot_of.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.positions[i].cast<double>() / voxel_m;
    const VoxelKey key{static_cast<std::int64_t>(std::floor(p.x())), static_cast<std::int64_t>(std::floor(p.y())),
                       static_cast<std::int64_t>(std::floor(p.z()))};
    const auto [it, inserted] = slot_of.try_emplace(key, voxels.size());
    if (inserted) voxels.emplace_back();
    slot[i] = it->second;
    voxels[it->second].sum += cloud.positions[i].cast<double>();
    ++voxels[it->second].count;
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    Voxel& v = voxels[slot[i]];
    const double d = (cloud.positions[i].cast<double>() - v.sum / static_cast<double>(v.count)).squaredNorm();
    if (d < v.best_distance) {
      v.best_distance = d;
      v.best = i;
    }
  }
  std::vector<std::size_t> kept;
  kept.reserve(voxels.size());
  for (const Voxel& v : voxels) kept.push_back(v.best);
  return cloud.select(kept);
}

PointCloud randomDownsample(const PointCloud& cloud, std::size_t count, std::uint64_t seed) {
  if (cloud.size() <= count) return cloud;
  std::vector<std::size_t> indices = allIndices(cloud.size());
  std::mt19937_64 rng(seed);
  // Partial Fisher-Yates: the first `count` slots become a uniform sample.
  for (std::size_t i = 0; i < count; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, indices.size() - 1);
    std::swap(indices[i], indices[pick(rng)]);
  }
  indices.resize(count);
  std::sort(indices.begin(), indices.end());
  return cloud.select(indices);
}

PointCloud uniformThenRandom(const PointCloud& cloud, double voxel_m, std::size_t count, std::uint64_t seed) {
  return randomDownsample(voxelDownsample(cloud, voxel_m), count, seed);
}

PointCloud sampleCloud(const PointCloud& raw, const SamplingConfig& config) {
  PointCloud cloud = rangeFilter(raw, config.near_m, config.far_m);
  if (config.remove_floor) cloud = removeFloor(cloud, config.floor, config.seed).remaining;
  if (config.voxel_m > 0.0) cloud = voxelDownsample(cloud, config.voxel_m);
  if (config.max_points > 0) cloud = randomDownsample(cloud, config.max_points, config.seed);
  return cloud;
}

}  // namespace tslam::registration
