#pragma once
// The channels a run logs for viewers beside its sensor streams, in
// Foxglove's published JSON schemas (foxglove.PoseInFrame,
// foxglove.PosesInFrame, foxglove.SceneUpdate), so that Foxglove draws the
// robot's poses, its trajectory and the pose graph without our code; the map
// is a sensor_msgs/msg/PointCloud2 (CDR). Poses are T_<frame>_robot.
#include <Eigen/Geometry>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "tslam/hal/log/message_codec.hpp"

namespace tslam::hal::log {

ChannelSpec posesChannelSpec(std::string topic);
std::string posesJson(Time stamp, const std::string& frame_id, std::span<const Eigen::Isometry3d> T_frame_robot);

// Frame transforms T_parent_child (foxglove.FrameTransforms), so that a
// viewer places each sensor frame's messages in the world.
ChannelSpec transformsChannelSpec(std::string topic);
struct FrameTransform {
  std::string parent_frame, child_frame;
  Eigen::Isometry3d T_parent_child = Eigen::Isometry3d::Identity();
};
std::string transformsJson(Time stamp, const std::vector<FrameTransform>& transforms);

// Line segments (the graph's edges) as one foxglove.SceneUpdate entity.
ChannelSpec sceneChannelSpec(std::string topic);
struct SceneLines {
  std::string entity_id;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> segments;
  Eigen::Vector4d rgba{0.2, 0.6, 1.0, 1.0};
};
std::string sceneJson(Time stamp, const std::string& frame_id, const std::vector<SceneLines>& lines);

// A map as sensor_msgs/msg/PointCloud2 (x y z float32).
ChannelSpec mapChannelSpec(std::string topic);
std::string mapCdr(Time stamp, const std::string& frame_id, std::span<const Eigen::Vector3f> points);

}  // namespace tslam::hal::log
