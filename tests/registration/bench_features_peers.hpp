#pragma once
// The peers of the feature registration benchmark: PCL's FPFH +
// SampleConsensusPrerejective and Open3D's FPFH + RANSAC feature matching,
// each compiled in only when found. Same voxelised input, same radii and
// inlier distance as ours, one thread.
#include <Eigen/Geometry>

#include "tslam/registration/point_cloud.hpp"

namespace tslam::registration::bench {

struct GlobalParams {
  int normal_neighbours = 15;
  double fpfh_radius_m = 1.0;
  double inlier_distance_m = 0.6;
  double edge_similarity = 0.9;  // edge-length pre-check (PCL: similarity threshold, Open3D: edge checker)
  int iterations = 10000;        // PCL at 50,000 took 33 s per pair here
};

// One global registration: the estimate of T_target_source from the voxelised
// clouds (each with its sensor at `viewpoint_*`), normals and features included.
struct GlobalInput {
  const PointCloud* source;
  const PointCloud* target;
  Eigen::Vector3f viewpoint_source, viewpoint_target;
};

#ifdef TSLAM_HAVE_PCL
Eigen::Isometry3d pclGlobal(const GlobalInput& input, const GlobalParams& params);
#endif
#ifdef TSLAM_HAVE_OPEN3D
Eigen::Isometry3d open3dGlobal(const GlobalInput& input, const GlobalParams& params);
#endif

}  // namespace tslam::registration::bench
