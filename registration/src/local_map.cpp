#include "tslam/registration/local_map.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

namespace tslam::registration {

std::size_t LocalMap::VoxelHash::operator()(const Eigen::Vector3i& v) const noexcept {
  // Teschner et al., "Optimized spatial hashing" (2003): three large primes.
  const auto u = v.cast<std::uint32_t>();
  return static_cast<std::size_t>((u.x() * 73856093u) ^ (u.y() * 19349669u) ^ (u.z() * 83492791u));
}

LocalMap::LocalMap(const LocalMapConfig& config) : config_(config) {
  if (!(config_.voxel_m > 0.0)) throw std::invalid_argument("local map: voxel_m must be > 0");
  if (config_.max_points_per_voxel < 1) throw std::invalid_argument("local map: max_points_per_voxel must be >= 1");
  if (!(config_.max_distance_m > 0.0)) throw std::invalid_argument("local map: max_distance_m must be > 0");
}

Eigen::Vector3i LocalMap::voxelOf(const Eigen::Vector3d& p_map) const {
  return (p_map / config_.voxel_m).array().floor().cast<int>();
}

void LocalMap::add(const std::vector<Eigen::Vector3f>& points_cloud, const Eigen::Isometry3d& T_map_cloud,
                   const Eigen::Vector3d& origin_map) {
  const auto capacity = static_cast<std::size_t>(config_.max_points_per_voxel);
  const double max_sq = config_.max_distance_m * config_.max_distance_m;
  for (const auto& p : points_cloud) {
    const Eigen::Vector3d p_map = T_map_cloud * p.cast<double>();
    if ((p_map - origin_map).squaredNorm() > max_sq) continue;
    auto& voxel = voxels_[voxelOf(p_map)];
    if (voxel.size() >= capacity) continue;
    voxel.push_back(p_map);
    ++points_;
  }
  dropFarFrom(origin_map);
}

// A voxel is judged by its first point: within a voxel edge of the others.
void LocalMap::dropFarFrom(const Eigen::Vector3d& origin_map) {
  const double max_sq = config_.max_distance_m * config_.max_distance_m;
  for (auto it = voxels_.begin(); it != voxels_.end();) {
    if ((it->second.front() - origin_map).squaredNorm() > max_sq) {
      points_ -= it->second.size();
      it = voxels_.erase(it);
    } else {
      ++it;
    }
  }
}

PointCloud LocalMap::pointsIn(const Eigen::Isometry3d& T_frame_map) const {
  // Hash order is not insertion order: sorted voxels make the cloud (and what
  // is registered against it) independent of the hash table's history.
  using Entry = std::pair<const Eigen::Vector3i, std::vector<Eigen::Vector3d>>;
  std::vector<const Entry*> ordered;
  ordered.reserve(voxels_.size());
  for (const auto& entry : voxels_) ordered.push_back(&entry);
  std::sort(ordered.begin(), ordered.end(), [](const Entry* a, const Entry* b) {
    return std::lexicographical_compare(a->first.data(), a->first.data() + 3, b->first.data(), b->first.data() + 3);
  });
  PointCloud cloud;
  cloud.positions.reserve(points_);
  for (const Entry* entry : ordered)
    for (const auto& p : entry->second) cloud.positions.push_back((T_frame_map * p).cast<float>());
  return cloud;
}

void LocalMap::clear() {
  voxels_.clear();
  points_ = 0;
}

}  // namespace tslam::registration
