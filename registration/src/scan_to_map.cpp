#include "tslam/registration/scan_to_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tslam/geometry/lie.hpp"

namespace tslam::registration {

AdaptiveThreshold::AdaptiveThreshold(const AdaptiveThresholdConfig& config) : config_(config) {
  if (!(config_.min_m > 0.0) || !(config_.max_m >= config_.min_m))
    throw std::invalid_argument("threshold: need 0 < min_m <= max_m (min_m " + std::to_string(config_.min_m) +
                                ", max_m " + std::to_string(config_.max_m) + ")");
}

void AdaptiveThreshold::update(const Eigen::Isometry3d& deviation, double motion_m) {
  if (motion_m < config_.min_motion_m) return;
  const double theta_rad = geometry::logSO3(deviation.linear()).norm();
  const double delta_m = 2.0 * config_.max_range_m * std::sin(theta_rad / 2.0) + deviation.translation().norm();
  sum_squared_ += delta_m * delta_m;
  ++samples_;
}

double AdaptiveThreshold::threshold_m() const noexcept {
  if (samples_ == 0) return std::clamp(config_.initial_m, config_.min_m, config_.max_m);
  return std::clamp(3.0 * std::sqrt(sum_squared_ / static_cast<double>(samples_)), config_.min_m, config_.max_m);
}

ScanToMap::ScanToMap(const ScanToMapConfig& config, const IcpConfig& icp, const NormalConfig& normals)
    : map_(config.map), threshold_(config.threshold), icp_(icp), normals_(normals) {}

RegistrationResult ScanToMap::align(const PreparedCloud& scan, const Eigen::Isometry3d& T_map_reference,
                                    const Eigen::Isometry3d& T_reference_scan_guess,
                                    const std::optional<MotionPrior>& prior) const {
  // The map's normals face the reference's sensor: every map point was seen
  // from a nearby pose of the same sensor.
  const PreparedCloud target = PreparedCloud::build(map_.pointsIn(T_map_reference.inverse()), normals_);
  IcpConfig icp = icp_;
  icp.max_correspondence_distance_m = threshold_.threshold_m();
  return IcpRegistration(icp).align(scan, target, T_reference_scan_guess, prior);
}

void ScanToMap::updateThreshold(const Eigen::Isometry3d& T_predicted, const Eigen::Isometry3d& T_estimated) {
  threshold_.update(T_predicted.inverse() * T_estimated, T_predicted.translation().norm());
}

void ScanToMap::insert(const PreparedCloud& scan, const Eigen::Isometry3d& T_map_scan,
                       const Eigen::Vector3d& origin_scan) {
  map_.add(scan.positions(), T_map_scan, T_map_scan * origin_scan);
}

}  // namespace tslam::registration
