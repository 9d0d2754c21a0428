#pragma once
// SE(3) exponential and logarithm in the tangent convention of
// registration.hpp ([tx ty tz rx ry rz], right perturbation), and the error
// measures used to compare an estimate with a reference.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tslam::registration {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Exp: tangent -> transform (rotation by the SO(3) exponential of [rx ry rz],
// translation through the left Jacobian).
Eigen::Isometry3d expSE3(const Vector6d& xi);
// Log, the inverse of expSE3.
Vector6d logSE3(const Eigen::Isometry3d& T);

struct PoseError {
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};
// Error of `estimate` against `reference`: the translation and rotation angle
// of reference^-1 * estimate.
PoseError poseError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& reference);

}  // namespace tslam::registration
