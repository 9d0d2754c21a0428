#include "tslam/registration/se3.hpp"

#include <cmath>

namespace tslam::registration {

PoseError poseError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& reference) {
  const Eigen::Isometry3d delta = reference.inverse() * estimate;
  const double cos_angle = std::clamp((delta.rotation().trace() - 1.0) / 2.0, -1.0, 1.0);
  return {delta.translation().norm(), std::acos(cos_angle) * 180.0 / M_PI};
}

}  // namespace tslam::registration
