#pragma once
// Sensor motions for hand-eye calibration (`tunnelslam calibrate handeye`,
// `bench calibration`): the SMS between two of the sensor's clouds, pairs of
// reference and sensor motions formed as the robot moves, and the passes that
// merge sweeps through the latest extrinsic. The algorithm only: files and
// the command line are the CLI's.
#include <Eigen/Geometry>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tslam/estimation/calibration/hand_eye.hpp"
#include "tslam/estimation/calibration/motion_pairs.hpp"
#include "tslam/geometry/rotation.hpp"
#include "tslam/hal/time.hpp"
#include "tslam/registration/filters.hpp"
#include "tslam/registration/registration.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app {

// What the calibration's matches change in the configured registration:
// normals over more neighbours (several rings, not one ring's line) and only
// planar targets. On the simulator a ring's line normals otherwise tilt the
// matched motion (docs/calibration.md).
struct CalibrationMatching {
  int normals_k = 30;
  double min_planarity = 0.5;
  void applyTo(registration::RegistrationConfig& registration) const {
    registration.normals.k_neighbours = normals_k;
    registration.icp.min_target_planarity = min_planarity;
  }
};

// The SMS between two clouds: T_sensor0_sensor1 = T_target_source with the
// later cloud as source, started from the reference motion seen through the
// extrinsic M.
class CloudMotion {
 public:
  CloudMotion(const registration::RegistrationConfig& config, double min_fitness)
      : config_(config), method_(registration::makeRegistration(config)), min_fitness_(min_fitness) {}

  void measure(const registration::PreparedCloud& target, const registration::PreparedCloud& source, const Eigen::Isometry3d& M,
               estimation::calibration::MotionPair& pair) const {
    const Eigen::Isometry3d guess = M.inverse() * pair.T_robot0_robot1 * M;
    const registration::RegistrationResult result = method_->align(source, target, guess);
    pair.T_sensor0_sensor1 = result.T_target_source;
    if (!result.ok()) {
      pair.sensor_valid = false;
      pair.failure = result.failure;
    } else if (result.fitness < min_fitness_) {
      pair.sensor_valid = false;
      pair.failure = "fitness " + std::to_string(result.fitness) + " below " + std::to_string(min_fitness_);
    }
  }
  registration::PointCloud sample(const registration::PointCloud& raw) const { return registration::sampleCloud(raw, config_.sampling); }
  registration::PreparedCloud prepareSampled(registration::PointCloud sampled) const {
    return registration::PreparedCloud::build(std::move(sampled), config_.normals);
  }
  // Sampled sweeps merged: voxels again, so the target stays as light as one sweep.
  registration::PreparedCloud prepareMerged(const registration::PointCloud& merged) const {
    return registration::PreparedCloud::build(merged, config_.sampling, config_.normals);
  }

 private:
  registration::RegistrationConfig config_;
  std::unique_ptr<registration::Registration> method_;
  double min_fitness_;
};

// Consecutive sensor sweeps in (deskewed, sensor frame, each with the
// reference pose at its stamp), one motion pair out each time the reference
// has moved enough since the previous frame. Both clouds of a match merge
// the frame's sweep with the `merge - 1` sweeps before it, placed by the
// reference's motion seen through the extrinsic M: a single VLP-16 sweep's
// far rings are lines whose normals are arbitrary, and its ring pattern
// moves with the sensor; point-to-plane ICP between two single sweeps tilts
// the measured rotation axis by tenths of a degree (what the mounting's roll
// and pitch are found from) and shortens the motion. Without a CloudMotion
// only the reference side of the pairs is formed and no cloud is asked for.
class SweepPairer {
 public:
  using CloudSource = std::function<registration::PointCloud()>;

  SweepPairer(const CloudMotion* motion, const Eigen::Isometry3d& M, const estimation::calibration::PairGap& gap, int merge)
      : motion_(motion), M_(M), gap_(gap), merge_(static_cast<std::size_t>(std::max(merge, 1))) {}

  std::optional<estimation::calibration::MotionPair> add(hal::Time stamp, const Eigen::Isometry3d& T_world_robot,
                                     const CloudSource& cloud_sensor) {
    const bool frame = !started_ || estimation::calibration::movedEnough(T_world_target_.inverse() * T_world_robot, gap_);
    if (motion_ != nullptr && (frame || merge_ > 1)) {
      recent_.push_back({T_world_robot, motion_->sample(cloud_sensor())});
      if (recent_.size() > merge_) recent_.pop_front();
    }
    if (!frame) return std::nullopt;
    std::optional<registration::PreparedCloud> current;
    if (motion_ != nullptr)
      current =
          recent_.size() > 1 ? motion_->prepareMerged(mergedRecent()) : motion_->prepareSampled(recent_.back().cloud);
    std::optional<estimation::calibration::MotionPair> pair;
    if (started_) {
      pair = estimation::calibration::referenceMotion(target_stamp_, T_world_target_, stamp, T_world_robot);
      if (motion_ != nullptr) motion_->measure(*target_, *current, M_, *pair);
    }
    target_ = std::move(current);
    started_ = true;
    target_stamp_ = stamp;
    T_world_target_ = T_world_robot;
    return pair;
  }

 private:
  struct Sweep {
    Eigen::Isometry3d T_world_robot;
    registration::PointCloud cloud;  // sampled, sensor frame
  };

  // The recent sweeps in the newest one's sensor frame.
  registration::PointCloud mergedRecent() const {
    const Sweep& anchor = recent_.back();
    registration::PointCloud merged = anchor.cloud;
    merged.times.clear();  // per-point times are per sweep: meaningless merged
    for (std::size_t k = 0; k + 1 < recent_.size(); ++k) {
      const Eigen::Isometry3d T_robotAnchor_robotK = anchor.T_world_robot.inverse() * recent_[k].T_world_robot;
      const Eigen::Isometry3f T_anchor_k = (M_.inverse() * T_robotAnchor_robotK * M_).cast<float>();
      for (const auto& p : recent_[k].cloud.positions) merged.positions.push_back(T_anchor_k * p);
      merged.intensities.insert(merged.intensities.end(), recent_[k].cloud.intensities.begin(),
                                recent_[k].cloud.intensities.end());
    }
    if (merged.intensities.size() != merged.positions.size()) merged.intensities.clear();
    return merged;
  }

  const CloudMotion* motion_;
  Eigen::Isometry3d M_;
  estimation::calibration::PairGap gap_;
  std::size_t merge_;
  std::deque<Sweep> recent_;
  std::optional<registration::PreparedCloud> target_;
  bool started_ = false;
  hal::Time target_stamp_{};
  Eigen::Isometry3d T_world_target_ = Eigen::Isometry3d::Identity();
};

// Single-sweep clouds give a first estimate; the clouds are then merged
// through the latest estimate, and the pairs formed again until it settles.
// The placement of the merged sweeps carries the extrinsic's error into the
// match (a pitch error tilts a merged floor, and the matched motion climbs
// with it), so the estimate converges over passes rather than in one.
// `form(merge, M)` forms the pairs.
template <typename FormPairs>
std::vector<estimation::calibration::MotionPair> mergedPairs(const FormPairs& form, int merge, int max_passes, const Eigen::Isometry3d& M0,
                                         const estimation::calibration::HandEyeConfig& solver, int* passes = nullptr) {
  std::vector<estimation::calibration::MotionPair> pairs = form(1, M0);
  if (passes != nullptr) *passes = 1;
  if (merge <= 1) return pairs;
  Eigen::Isometry3d M = estimation::calibration::calibrateHandEye(pairs, M0, solver).T_robot_sensor;
  for (int pass = 2; pass <= max_passes; ++pass) {
    pairs = form(merge, M);
    if (passes != nullptr) *passes = pass;
    const Eigen::Isometry3d next = estimation::calibration::calibrateHandEye(pairs, M0, solver).T_robot_sensor;
    const Eigen::Isometry3d change = M.inverse() * next;
    M = next;
    if (change.translation().norm() < 5e-4 && Eigen::AngleAxisd(change.linear()).angle() < 0.01 * geometry::kDegToRad) break;
  }
  return pairs;
}

}  // namespace tslam::app
