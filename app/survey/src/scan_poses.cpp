#include "tslam/app/scan_poses.hpp"

#include <algorithm>
#include <map>
#include <numbers>
#include <stdexcept>

#include "tslam/geometry/rotation.hpp"
#include "tslam/registration/prepared_cloud.hpp"
#include "tslam/registration/registration.hpp"

namespace tslam::app {

namespace {

using geometry::kDegToRad;

registration::PointCloud toRobotCloud(const hal::LidarScan& scan, const Eigen::Isometry3d& T_robot_sensor) {
  registration::PointCloud cloud;
  cloud.positions.reserve(scan.points.size());
  const Eigen::Isometry3f T = T_robot_sensor.cast<float>();
  for (const auto& p : scan.points) {
    const Eigen::Vector3f v(p.x, p.y, p.z);
    if (v.allFinite()) {
      cloud.positions.push_back(T * v);
      cloud.intensities.push_back(p.intensity);
    }
  }
  return cloud;
}

class ScanMatcher {
 public:
  ScanMatcher(const std::vector<OdometryScan>& scans, const ScanPlacementConfig& config)
      : scans_(scans), config_(config), registration_(registration::makeRegistration(config.registration)) {
    normals_ = config.registration.normals;
    normals_.viewpoint = config.T_robot_sensor.translation().cast<float>();
    const double it = 1.0 / (config.prior_sigma_m * config.prior_sigma_m);
    const double ir = 1.0 / (config.prior_sigma_deg * config.prior_sigma_deg * kDegToRad * kDegToRad);
    prior_information_.diagonal() << it, it, it, ir, ir, ir;
  }

  // T_keyframe_scan by registration, or nullopt when the match is not usable.
  std::optional<Eigen::Isometry3d> match(std::size_t keyframe_scan, std::size_t scan,
                                         const Eigen::Isometry3d& T_keyframe_scan_guess) {
    const auto& target = prepared(keyframe_scan);
    const auto source = registration::PreparedCloud::build(toRobotCloud(scans_[scan].scan, config_.T_robot_sensor),
                                                           config_.registration.sampling, normals_);
    const registration::MotionPrior prior{T_keyframe_scan_guess, prior_information_};
    const auto r = registration_->align(source, target, T_keyframe_scan_guess, prior);
    if (!r.ok() || r.fitness < config_.min_fitness) return std::nullopt;
    const Eigen::Isometry3d correction = T_keyframe_scan_guess.inverse() * r.T_target_source;
    if (correction.translation().norm() > config_.max_disagreement_m ||
        Eigen::AngleAxisd(correction.linear()).angle() > config_.max_disagreement_deg * kDegToRad)
      return std::nullopt;
    return r.T_target_source;
  }

 private:
  const registration::PreparedCloud& prepared(std::size_t scan) {
    auto it = targets_.find(scan);
    if (it == targets_.end()) {
      // Scans come in time order: a keyframe's cloud is not needed again once passed.
      while (targets_.size() > 2) targets_.erase(targets_.begin());
      it =
          targets_
              .emplace(scan, registration::PreparedCloud::build(toRobotCloud(scans_[scan].scan, config_.T_robot_sensor),
                                                                config_.registration.sampling, normals_))
              .first;
    }
    return it->second;
  }

  const std::vector<OdometryScan>& scans_;
  const ScanPlacementConfig& config_;
  std::unique_ptr<registration::Registration> registration_;
  registration::NormalConfig normals_;
  registration::Matrix6d prior_information_ = registration::Matrix6d::Zero();
  std::map<std::size_t, registration::PreparedCloud> targets_;
};

// Index of the scan at each keyframe's stamp.
std::vector<std::size_t> keyframeScans(const std::vector<OdometryScan>& scans, const eval::Trajectory& keyframes) {
  std::vector<std::size_t> indices;
  indices.reserve(keyframes.size());
  for (const auto& kf : keyframes) {
    const auto it = std::lower_bound(scans.begin(), scans.end(), kf.stamp,
                                     [](const OdometryScan& s, hal::Time t) { return s.scan.stamp < t; });
    if (it == scans.end() || it->scan.stamp != kf.stamp)
      throw std::invalid_argument("placeScans: no scan at the keyframe stamp " +
                                  std::to_string(hal::toSeconds(kf.stamp)));
    indices.push_back(static_cast<std::size_t>(it - scans.begin()));
  }
  return indices;
}

// The keyframe nearest in time to a scan (k: the last keyframe not after it, or 0).
std::size_t nearestKeyframe(const eval::Trajectory& keyframes, hal::Time t) {
  const auto after = std::upper_bound(keyframes.begin(), keyframes.end(), t,
                                      [](hal::Time x, const eval::StampedPose& p) { return x < p.stamp; });
  if (after == keyframes.begin()) return 0;
  const auto before = std::prev(after);
  if (after == keyframes.end() || t - before->stamp <= after->stamp - t)
    return static_cast<std::size_t>(before - keyframes.begin());
  return static_cast<std::size_t>(after - keyframes.begin());
}

}  // namespace

std::vector<PlacedScan> placeScans(const std::vector<OdometryScan>& scans, const eval::Trajectory& keyframes,
                                   const ScanPlacementConfig& config, ScanPlacementStats* stats) {
  if (keyframes.empty()) throw std::invalid_argument("placeScans: no keyframes");
  const std::vector<std::size_t> keyframe_scan = keyframeScans(scans, keyframes);
  ScanPlacementStats counts;
  ScanMatcher matcher(scans, config);
  std::vector<PlacedScan> placed;
  placed.reserve(scans.size());
  std::size_t next_keyframe = 0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    PlacedScan p;
    p.stamp = scans[i].scan.stamp;
    if (next_keyframe < keyframe_scan.size() && keyframe_scan[next_keyframe] == i) {
      p.T_world_robot = keyframes[next_keyframe++].T_world_robot;
      ++counts.keyframes;
      placed.push_back(p);
      continue;
    }
    const std::size_t k = nearestKeyframe(keyframes, p.stamp);
    counts.outside += p.stamp < keyframes.front().stamp || p.stamp > keyframes.back().stamp;
    const OdometryScan& anchor = scans[keyframe_scan[k]];
    const Eigen::Isometry3d guess = anchor.T_odom_robot.inverse() * scans[i].T_odom_robot;
    const auto matched = matcher.match(keyframe_scan[k], i, guess);
    p.placement = matched ? ScanPlacement::matched : ScanPlacement::odometry;
    ++(matched ? counts.matched : counts.odometry);
    p.T_world_robot = keyframes[k].T_world_robot * matched.value_or(guess);
    placed.push_back(p);
  }
  if (stats) *stats = counts;
  return placed;
}

}  // namespace tslam::app
