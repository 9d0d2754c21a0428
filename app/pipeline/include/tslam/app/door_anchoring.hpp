#pragma once
// Step 10 for section doors: associate door detections with the known door
// list by their predicted position, confirm them over consecutive keyframes,
// and turn a confirmed door into an anchor (a pose prior) of the keyframe.
// A false detection fails the gate or the confirmation; a missed door is
// counted when the robot passes it without an anchor. Neither touches the map.
#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tslam/app/door_detector.hpp"
#include "tslam/app/pipeline_config.hpp"
#include "tslam/geometry/lie.hpp"

namespace tslam::app {

using geometry::Matrix6d;

struct KnownDoor {
  std::string id;
  Eigen::Isometry3d T_world_door = Eigen::Isometry3d::Identity();  // x through the opening, z up
  double wall_thickness_m = 0.0;
  // Standard deviations of the surveyed pose (the site file's): they widen
  // the anchor beside the detection's own (pipeline.doors.sigma_*), in
  // quadrature. 0: the pose is exact (the simulator's doors).
  double sigma_position_m = 0.0;
  double sigma_heading_deg = 0.0;
};

struct DoorAnchor {
  std::string door_id;
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
  // g2o convention of a prior on the robot pose: error translation in the
  // robot frame, rotation as the quaternion's vector part.
  Matrix6d information = Matrix6d::Identity();
};

struct DoorStats {
  int detections = 0;  // keyframes in which a door-like wall was seen
  int associated = 0;  // detections within the gate of a known door
  int rejected = 0;    // detections matching no known door
  int anchored = 0;    // doors turned into anchors
  int missed = 0;      // known doors passed without an anchor
};

class DoorAnchoring {
 public:
  DoorAnchoring(std::vector<KnownDoor> doors, const DoorConfig& config);

  // One keyframe: its detection (if any) and its current pose estimate in
  // the world. Returns an anchor once a door is confirmed.
  std::optional<DoorAnchor> update(const std::optional<DoorObservation>& observation,
                                   const Eigen::Isometry3d& T_world_robot);
  const DoorStats& stats() const noexcept { return stats_; }
  const std::vector<KnownDoor>& doors() const noexcept { return doors_; }

 private:
  struct Candidate {
    std::size_t door = 0;
    Eigen::Vector3d p_world_door_seen = Eigen::Vector3d::Zero();
    int confirmations = 0;
  };

  std::optional<std::size_t> associate(const Eigen::Isometry3d& T_world_door_seen) const;
  DoorAnchor makeAnchor(std::size_t door, const DoorObservation& observation, bool travelling_forward) const;
  void countPassedDoors(const Eigen::Isometry3d& T_world_robot);

  std::vector<KnownDoor> doors_;
  DoorConfig config_;
  DoorStats stats_;
  std::optional<Candidate> candidate_;
  std::vector<bool> anchored_;
  std::map<std::size_t, double> last_side_;  // door -> robot's x in the door frame at the last keyframe
};

// Information of a pose prior with independent standard deviations along
// the robot's axes, in the g2o convention (the quaternion vector is half the
// rotation angle, hence the factor 4 on rotations).
Matrix6d priorInformation(double sigma_x_m, double sigma_y_m, double sigma_z_m, double sigma_roll_rad,
                          double sigma_pitch_rad, double sigma_yaw_rad);

}  // namespace tslam::app
