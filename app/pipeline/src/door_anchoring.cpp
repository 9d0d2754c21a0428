#include "tslam/app/door_anchoring.hpp"
#include "tslam/geometry/rotation.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace tslam::app {

namespace {
using geometry::kDegToRad;
constexpr double kPassingRadius_m = 15.0;  // doors nearer than this are watched for passing
}  // namespace

Matrix6d priorInformation(double sigma_x_m, double sigma_y_m, double sigma_z_m, double sigma_roll_rad,
                          double sigma_pitch_rad, double sigma_yaw_rad) {
  Matrix6d info = Matrix6d::Zero();
  const double sigmas[6] = {sigma_x_m,          sigma_y_m,           sigma_z_m,
                            sigma_roll_rad / 2, sigma_pitch_rad / 2, sigma_yaw_rad / 2};
  for (int i = 0; i < 6; ++i) info(i, i) = 1.0 / (sigmas[i] * sigmas[i]);
  return info;
}

DoorAnchoring::DoorAnchoring(std::vector<KnownDoor> doors, const DoorConfig& config)
    : doors_(std::move(doors)), config_(config), anchored_(doors_.size(), false) {}

// The nearest known door within the gate, and only if it is unambiguous:
// the runner-up must be at least twice as far. A wide gate then survives
// the drift of a long stretch, and a detection between two doors is refused.
std::optional<std::size_t> DoorAnchoring::associate(const Eigen::Isometry3d& T_world_door_seen) const {
  std::optional<std::size_t> best;
  double best_distance = std::numeric_limits<double>::infinity();
  double runner_up = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < doors_.size(); ++i) {
    // The wall's normal must be parallel to the known door's (either way round).
    const double cos_angle = std::abs(doors_[i].T_world_door.linear().col(0).dot(T_world_door_seen.linear().col(0)));
    if (cos_angle <= std::cos(30 * kDegToRad)) continue;
    const double d = (doors_[i].T_world_door.translation() - T_world_door_seen.translation()).head<2>().norm();
    if (d < best_distance) {
      runner_up = best_distance;
      best_distance = d;
      best = i;
    } else {
      runner_up = std::min(runner_up, d);
    }
  }
  if (!best || best_distance >= config_.association_gate_m || runner_up < 2.0 * best_distance) return std::nullopt;
  return best;
}

DoorAnchor DoorAnchoring::makeAnchor(std::size_t door, const DoorObservation& observation,
                                     bool travelling_forward) const {
  const KnownDoor& known = doors_[door];
  // The detector sees the near face; the door frame sits in the mid-plane.
  const Eigen::Isometry3d T_robot_door_travel =
      observation.T_robot_door * Eigen::Translation3d(known.wall_thickness_m / 2, 0.0, 0.0);
  // The known frame's x points to increasing chainage; the detected one
  // along the robot's travel.
  const Eigen::Isometry3d T_door_travel =
      travelling_forward ? Eigen::Isometry3d::Identity()
                         : Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()));
  DoorAnchor anchor;
  anchor.door_id = known.id;
  anchor.T_world_robot = known.T_world_door * T_door_travel * T_robot_door_travel.inverse();
  const double p = known.sigma_position_m, h = known.sigma_heading_deg;
  anchor.information =
      priorInformation(std::hypot(config_.sigma_along_m, p), std::hypot(config_.sigma_across_m, p),
                       std::hypot(config_.sigma_vertical_m, p), config_.sigma_tilt_deg * kDegToRad,
                       config_.sigma_tilt_deg * kDegToRad, std::hypot(config_.sigma_yaw_deg, h) * kDegToRad);
  return anchor;
}

void DoorAnchoring::countPassedDoors(const Eigen::Isometry3d& T_world_robot) {
  for (std::size_t i = 0; i < doors_.size(); ++i) {
    const Eigen::Vector3d p_door_robot = doors_[i].T_world_door.inverse() * T_world_robot.translation();
    if (p_door_robot.norm() > kPassingRadius_m) {
      last_side_.erase(i);
      continue;
    }
    const auto previous = last_side_.find(i);
    if (previous != last_side_.end() && (previous->second < 0) != (p_door_robot.x() < 0) && !anchored_[i])
      ++stats_.missed;
    last_side_[i] = p_door_robot.x();
  }
}

std::optional<DoorAnchor> DoorAnchoring::update(const std::optional<DoorObservation>& observation,
                                                const Eigen::Isometry3d& T_world_robot) {
  countPassedDoors(T_world_robot);
  if (!observation) return std::nullopt;
  ++stats_.detections;
  const Eigen::Isometry3d T_world_door_seen = T_world_robot * observation->T_robot_door;
  const auto door = associate(T_world_door_seen);
  if (!door) {
    ++stats_.rejected;
    candidate_.reset();
    return std::nullopt;
  }
  ++stats_.associated;
  if (anchored_[*door]) return std::nullopt;

  const Eigen::Vector3d p_seen = T_world_door_seen.translation();
  if (candidate_ && candidate_->door == *door &&
      (candidate_->p_world_door_seen - p_seen).norm() <= config_.track_tolerance_m) {
    ++candidate_->confirmations;
    candidate_->p_world_door_seen = p_seen;
  } else {
    candidate_ = Candidate{*door, p_seen, 1};
  }
  if (candidate_->confirmations < config_.confirmations) return std::nullopt;

  const bool forward = T_world_door_seen.linear().col(0).dot(doors_[*door].T_world_door.linear().col(0)) > 0;
  anchored_[*door] = true;
  ++stats_.anchored;
  candidate_.reset();
  return makeAnchor(*door, *observation, forward);
}

}  // namespace tslam::app
