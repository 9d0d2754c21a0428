#pragma once
// The error measures used to compare an estimate with a reference (the SE(3)
// exponential and logarithm are in tslam/geometry/lie.hpp).
#include <Eigen/Geometry>

#include "tslam/geometry/lie.hpp"

namespace tslam::registration {

using geometry::Vector6d;

struct PoseError {
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};
// Error of `estimate` against `reference`: the translation and rotation angle
// of reference^-1 * estimate.
PoseError poseError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& reference);

}  // namespace tslam::registration
