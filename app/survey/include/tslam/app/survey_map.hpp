#pragma once
// The survey's map as it stands: every keyframe's cloud (the keyframe store's
// files) at its optimised pose, merged and voxel-downsampled, world frame;
// and a consistency figure for it that needs no ground truth.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "tslam/app/pipeline.hpp"

namespace tslam::app {

// Empty when the store keeps its clouds in memory only (no folder).
std::vector<Eigen::Vector3f> surveyMap(const Pipeline& pipeline, double voxel_m);

// The mean map entropy (Droeschel and Behnke 2018): for each sampled point
// with enough neighbours within radius_m, 0.5 ln det(2 pi e Sigma) of their
// covariance, averaged. A map drawn twice where it was seen twice (a loop
// not closed, a drifted revisit) spreads each neighbourhood and raises it;
// lower is sharper. A planar map (a 2D laser's, every z equal) is scored in
// the plane. NaN when no point has enough neighbours.
struct MapConsistency {
  double mean_entropy = 0.0;
  std::size_t points_scored = 0;
  double radius_m = 0.0;
  bool planar = false;
};
MapConsistency mapConsistency(const std::vector<Eigen::Vector3f>& map_world, double radius_m = 0.3,
                              std::size_t max_points = 20000);

}  // namespace tslam::app
