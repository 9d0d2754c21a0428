#pragma once
// The local map of scan-to-map registration (the KISS-ICP idea, Vizzo et
// al., RA-L 2023, Sec. III-C/D): the points of the last tens of metres in a
// voxel hash, a few points per voxel, registered against instead of the
// previous scan alone. A map built from many scans has no gaps between a
// scanner's rings, so its normals are fitted to surfaces rather than to ring
// lines; and a match against it is tied to everything the map saw, not to one
// earlier cloud, so its error does not add up match after match.
//
// Knows nothing of sensors: points in the map's frame, an origin in it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <unordered_map>
#include <vector>

#include "tslam/registration/point_cloud.hpp"

namespace tslam::registration {

struct LocalMapConfig {
  double voxel_m = 0.5;          // edge of a hash voxel
  int max_points_per_voxel = 6;  // a voxel keeps its first points only: the map does not follow the newest scan
  // Voxels whose points are all farther than this from the newest origin are
  // dropped (the range of what a scan there can overlap).
  double max_distance_m = 40.0;
};

class LocalMap {
 public:
  // Throws std::invalid_argument on a non-positive voxel, count or distance.
  explicit LocalMap(const LocalMapConfig& config = {});

  // Adds a cloud's points, placed in the map by T_map_cloud and seen from
  // `origin_map`, then drops the voxels beyond max_distance_m of that origin.
  void add(const std::vector<Eigen::Vector3f>& points_cloud, const Eigen::Isometry3d& T_map_cloud,
           const Eigen::Vector3d& origin_map);
  // Every point of the map, mapped into another frame: p_frame = T_frame_map * p_map,
  // in an order that depends on the voxels only (not on the hash table's history).
  PointCloud pointsIn(const Eigen::Isometry3d& T_frame_map) const;

  std::size_t size() const noexcept { return points_; }
  std::size_t voxels() const noexcept { return voxels_.size(); }
  bool empty() const noexcept { return points_ == 0; }
  void clear();
  const LocalMapConfig& config() const noexcept { return config_; }

 private:
  struct VoxelHash {
    std::size_t operator()(const Eigen::Vector3i& v) const noexcept;
  };
  Eigen::Vector3i voxelOf(const Eigen::Vector3d& p_map) const;
  void dropFarFrom(const Eigen::Vector3d& origin_map);

  LocalMapConfig config_;
  // Points kept in double: the map's frame is the survey's, kilometres wide.
  std::unordered_map<Eigen::Vector3i, std::vector<Eigen::Vector3d>, VoxelHash> voxels_;
  std::size_t points_ = 0;
};

}  // namespace tslam::registration
