#pragma once
// Fast point feature histograms (Rusu, Blodow & Beetz, ICRA 2009) and the
// persistence filter over scales (Rusu et al., IROS 2008).
//
// For a pair of oriented points (p_s, n_s), (p_t, n_t), d = p_t - p_s, with
// the source chosen as the point whose normal is closer to the line between
// them: the Darboux frame u = n_s, v = u x d/|d|, w = u x v gives
//   alpha = v . n_t,  phi = u . d/|d|,  theta = atan2(w . n_t, u . n_t).
// SPFH(p): the three 11-bin histograms of those over p's neighbours within
// the radius, each normalised to sum 100. FPFH(p) = SPFH(p) + (1/k) sum_k
// SPFH(p_k) / |p_k - p|, re-normalised to 100 per sub-histogram.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::registration {

inline constexpr int kFpfhBinsPerAngle = 11;
inline constexpr int kFpfhSize = 3 * kFpfhBinsPerAngle;
using FpfhDescriptor = Eigen::Matrix<float, kFpfhSize, 1>;

struct FpfhConfig {
  double radius_m = 1.0;   // support radius (of the SPFH and of the weighted sum)
  int min_neighbours = 5;  // a point with fewer neighbours that have normals gets no descriptor
  int threads = 1;         // worker threads; the result does not depend on it
};

struct FpfhFeatures {
  std::vector<std::size_t> indices;         // points (of the cloud) that got a descriptor
  std::vector<FpfhDescriptor> descriptors;  // one per entry of `indices`
};

// Descriptors of the cloud's points at `indices` (those without a normal or
// with too few neighbours are left out). Throws std::invalid_argument for a
// non-positive radius or an index out of range.
FpfhFeatures computeFpfh(const PreparedCloud& cloud, const std::vector<std::size_t>& indices, const FpfhConfig& config);

struct PersistenceConfig {
  // Off by default: it computes the descriptors at every scale below, and
  // on ISS key points (already chosen for saliency) it did not raise the
  // success rate (docs/benchmarks.md, Feature registration).
  bool enabled = false;
  // Support radii, as multiples of FpfhConfig::radius_m, ascending; the
  // descriptor kept is the one at scale 1 (which must be in the list).
  std::vector<double> scales{0.75, 1.0, 1.25};
  // At one scale a descriptor is distinctive if its L1 distance to the mean
  // descriptor exceeds mean + beta * stddev of those distances. A point is
  // persistent if distinctive at two consecutive scales.
  double beta = -0.25;
};

// The FPFH at FpfhConfig::radius_m of the points at `indices` that persist
// across scales (all of them, when persistence is disabled). Throws
// std::invalid_argument for fewer than two scales, or scales that are not
// ascending, positive and containing 1.
FpfhFeatures computePersistentFpfh(const PreparedCloud& cloud, const std::vector<std::size_t>& indices,
                                   const FpfhConfig& config, const PersistenceConfig& persistence);

}  // namespace tslam::registration
