#pragma once
// Synthetic scans of simple scenes, for tests and benchmarks: points sampled
// on the scene's surfaces (with Gaussian noise), expressed in a sensor frame
// and limited to the sensor's range. Same seed, same cloud.
#include <Eigen/Geometry>
#include <cstdint>

#include "tslam/registration/point_cloud.hpp"

namespace tslam::registration::synthetic {

struct ScanConfig {
  double spacing_m = 0.1;  // mean distance between surface samples
  double noise_m = 0.005;  // standard deviation of the noise along each axis
  double range_m = 30.0;   // points farther than this from the sensor are not seen
  std::uint64_t seed = 1;
};

// A closed box room (floor, ceiling, four walls) of the given size centred on
// the world origin, with a pillar and a table-sized box inside.
PointCloud roomScan(const Eigen::Vector3d& size_m, const Eigen::Isometry3d& T_world_sensor, const ScanConfig& config);

// A straight corridor along world x (floor at z = 0, width and height given,
// length `length_m` centred on x = 0). `with_features` adds door frames and
// wall-mounted boxes at irregular positions; without them the corridor is
// featureless and translation along x is unobservable.
PointCloud corridorScan(double length_m, double width_m, double height_m, bool with_features,
                        const Eigen::Isometry3d& T_world_sensor, const ScanConfig& config);

}  // namespace tslam::registration::synthetic
