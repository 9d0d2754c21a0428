#pragma once
// Recognises a section door ahead of the robot in a cloud (robot frame): a
// wall across the tunnel with an opening. Side walls run along x, magnets
// and cabinets stand on one side only; a door wall is the only thing that
// covers most of the lateral band at a single depth, on both sides of the
// robot's path.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "tslam/app/pipeline_config.hpp"

namespace tslam::app {

struct DoorObservation {
  double range_m = 0.0;    // distance along robot x to the wall's mid-plane at y = 0
  double lateral_m = 0.0;  // robot-frame y of the opening's centre
  double yaw_rad = 0.0;    // wall normal's heading in the robot frame (0: square to the robot)
  double coverage = 0.0;   // fraction of the lateral band covered
  int points = 0;
  // Door frame (origin on the floor at the opening's centre, x through the
  // opening along the robot's direction of travel) in the robot frame.
  Eigen::Isometry3d T_robot_door = Eigen::Isometry3d::Identity();
};

std::optional<DoorObservation> detectDoor(const std::vector<Eigen::Vector3f>& points_robot, const DoorConfig& config);

}  // namespace tslam::app
