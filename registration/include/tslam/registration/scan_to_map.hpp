#pragma once
// Scan-to-map registration (KISS-ICP, Vizzo et al., RA-L 2023): each scan
// matched against the local map (local_map.hpp) at an adaptive
// correspondence distance, then added to the map at the pose it was given.
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>

#include "tslam/registration/icp.hpp"
#include "tslam/registration/local_map.hpp"
#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::registration {

// KISS-ICP's adaptive correspondence distance (Sec. III-B, eq. 4-5): the
// deviation of each registration from its prediction (here the EKF
// increment), as the displacement it makes at max_range_m,
//   delta = 2 r_max sin(theta / 2) + |t|,
// and the threshold three standard deviations of those deviations, clamped
// to [min_m, max_m]. Until the first increment longer than min_motion_m
// (the robot standing still says nothing of the prediction) it is initial_m.
struct AdaptiveThresholdConfig {
  double initial_m = 0.5;
  double min_m = 0.15;  // the map's own spacing and noise: never tighter
  double max_m = 1.0;
  double max_range_m = 40.0;
  double min_motion_m = 0.05;  // increments shorter than this do not update it
};

class AdaptiveThreshold {
 public:
  // Throws std::invalid_argument unless 0 < min_m <= max_m.
  explicit AdaptiveThreshold(const AdaptiveThresholdConfig& config = {});
  // The registration's T_prediction_estimate (prediction^-1 * estimate) for
  // an increment of length `motion_m`.
  void update(const Eigen::Isometry3d& deviation, double motion_m);
  double threshold_m() const noexcept;
  std::size_t samples() const noexcept { return samples_; }

 private:
  AdaptiveThresholdConfig config_;
  double sum_squared_ = 0.0;
  std::size_t samples_ = 0;
};

struct ScanToMapConfig {
  LocalMapConfig map;
  AdaptiveThresholdConfig threshold;
};

// Solution remapping and the prior (icp.hpp) work as in any other match:
// along degenerate directions the prior holds.
class ScanToMap {
 public:
  ScanToMap(const ScanToMapConfig& config, const IcpConfig& icp, const NormalConfig& normals);

  bool ready() const noexcept { return !map_.empty(); }
  // T_reference_scan: the map is expressed in the reference frame (a recent
  // pose, so that the floats of the target stay small) at T_map_reference,
  // and the scan registered to it from the guess; the prior is on
  // T_reference_scan too.
  RegistrationResult align(const PreparedCloud& scan, const Eigen::Isometry3d& T_map_reference,
                           const Eigen::Isometry3d& T_reference_scan_guess,
                           const std::optional<MotionPrior>& prior) const;
  // The accepted estimate against its prediction, for the threshold.
  void updateThreshold(const Eigen::Isometry3d& T_predicted, const Eigen::Isometry3d& T_estimated);
  // The scan's points joined to the map at T_map_scan, seen from origin_scan
  // (the sensor, in the scan's frame).
  void insert(const PreparedCloud& scan, const Eigen::Isometry3d& T_map_scan, const Eigen::Vector3d& origin_scan);

  double threshold_m() const noexcept { return threshold_.threshold_m(); }
  const LocalMap& map() const noexcept { return map_; }

 private:
  LocalMap map_;
  AdaptiveThreshold threshold_;
  IcpConfig icp_;
  NormalConfig normals_;
};

}  // namespace tslam::registration
