#pragma once
// Steps 3-4 of the flow: a sensor's measurement becomes a point cloud in the
// robot frame at the keyframe's time. A LIDAR sweep is deskewed with the
// EKF's motion during the sweep; an RGB-D frame is back-projected.
#include <Eigen/Geometry>
#include <functional>
#include <optional>

#include "tslam/hal/messages.hpp"
#include "tslam/registration/point_cloud.hpp"

namespace tslam::app {

// T_odom_robot at a time, or nullopt if the EKF cannot say.
using PoseLookup = std::function<std::optional<Eigen::Isometry3d>(hal::Time)>;

// Points of `scan` in the robot frame at scan.stamp. With a pose lookup,
// each point is moved by the robot's motion between scan.stamp and its own
// time (the lookup is sampled at `samples` instants across the sweep and
// interpolated between them). Non-finite points are dropped.
registration::PointCloud lidarToRobot(const hal::LidarScan& scan, const Eigen::Isometry3d& T_robot_lidar,
                                      const PoseLookup& T_odom_robot_at, int samples = 20);

// Every `stride`-th pixel of the depth image with a return, in the robot frame.
registration::PointCloud rgbdToRobot(const hal::RgbdFrame& frame, const Eigen::Isometry3d& T_robot_camera, int stride);

// The end of a scan's sweep (the latest point time).
hal::Time sweepEnd(const hal::LidarScan& scan);

}  // namespace tslam::app
