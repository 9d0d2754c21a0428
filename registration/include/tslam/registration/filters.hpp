#pragma once
// Cloud filters and sampling. Each is a pure function of its input (and of a
// seed where it draws random numbers): same input and seed, same output.
#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "tslam/registration/point_cloud.hpp"

namespace tslam::registration {

// Keeps points whose distance from the cloud's origin (the sensor) lies in
// [near_m, far_m].
PointCloud rangeFilter(const PointCloud& cloud, double near_m, double far_m);

struct FloorConfig {
  int ransac_iterations = 200;       // plane hypotheses drawn
  double distance_m = 0.05;          // a point within this of the plane is floor
  double max_tilt_deg = 15.0;        // the plane's normal must be this close to +z
  double min_sensor_height_m = 0.0;  // the sensor (origin) must be at least this far above the plane
};

struct FloorRemoval {
  PointCloud remaining;                  // the cloud without the floor points
  std::optional<Eigen::Vector4d> plane;  // n.x n.y n.z d with n.p + d = 0, n up; none if no floor found
  std::size_t removed = 0;
};

// RANSAC over 3-point plane hypotheses restricted to near-horizontal planes.
FloorRemoval removeFloor(const PointCloud& cloud, const FloorConfig& config, std::uint64_t seed);

// Uniform sampling: one point per cubic voxel of edge `voxel_m`, the measured
// point nearest to the voxel's centroid (so every attribute stays a real
// measurement). Voxels appear in the order of their first point.
PointCloud voxelDownsample(const PointCloud& cloud, double voxel_m);

// `count` points drawn without replacement, kept in their original order;
// the whole cloud if it has no more than `count` points.
PointCloud randomDownsample(const PointCloud& cloud, std::size_t count, std::uint64_t seed);

// The paper's combination: uniform (voxel) sampling, then random sampling
// down to at most `count` points.
PointCloud uniformThenRandom(const PointCloud& cloud, double voxel_m, std::size_t count, std::uint64_t seed);

// The preprocessing of a raw scan before registration, in this order:
// range filter, optional floor removal, voxel, random.
struct SamplingConfig {
  double near_m = 0.5;        // drop returns closer than this (robot body, dust)
  double far_m = 100.0;       // drop returns farther than this
  bool remove_floor = false;  // RANSAC floor removal
  FloorConfig floor;
  double voxel_m = 0.25;       // uniform sampling voxel edge; 0 disables
  std::size_t max_points = 0;  // random sampling down to this count; 0 disables
  std::uint64_t seed = 1;      // seed of the random choices
};

PointCloud sampleCloud(const PointCloud& raw, const SamplingConfig& config);

}  // namespace tslam::registration
