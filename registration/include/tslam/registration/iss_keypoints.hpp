#pragma once
// Intrinsic shape signatures key points (Zhong, ICCV workshops 2009): points
// whose neighbourhood is distinctly three-dimensional (no two covariance
// eigenvalues alike, so the local frame is well defined) and whose smallest
// eigenvalue, the saliency, is a local maximum.
#include <cstddef>
#include <vector>

#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::registration {

struct IssConfig {
  double salient_radius_m = 0.5;  // covariance over the neighbours within this radius
  double non_max_radius_m = 0.5;  // a key point's saliency is the largest within this radius
  double gamma_21 = 0.975;        // keep a point only if l1 / l0 < gamma_21 (l0 >= l1 >= l2)...
  double gamma_32 = 0.975;        // ...and l2 / l1 < gamma_32
  // ...and l2 / l0 >= min_l2_ratio: on a plane and along its border l2 is
  // sensor noise (about 0.01 of l0 for 2 cm noise at 0.5 m), not shape.
  double min_l2_ratio = 0.03;
  int min_neighbours = 6;         // fewer neighbours in the salient radius: not a key point
  std::size_t max_keypoints = 0;  // keep only the most salient ones; 0 keeps all
  int threads = 1;                // worker threads; the result does not depend on it
};

// Indices into cloud.positions() of the key points, ascending. The
// neighbourhood covariance is not density-weighted (Zhong's 1/density
// weights): the clouds are voxel-sampled, so their density is uniform.
// Throws std::invalid_argument for a non-positive radius.
std::vector<std::size_t> detectIssKeypoints(const PreparedCloud& cloud, const IssConfig& config);

}  // namespace tslam::registration
