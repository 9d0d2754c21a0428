#pragma once
// ROS 2 messages written by tunnelslam (the field log's LIDAR, camera and
// map channels), so that a viewer (Foxglove, rosbag2, any CDR reader) decodes
// them from the ros2msg schema embedded in the file. The definitions are the
// ROS 2 interface definitions (common_interfaces; realsense2_camera_msgs for
// the aligned colour + depth pair), with every referenced type after a
// "MSG: <type>" separator, as rosbag2 writes them.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tslam/hal/messages.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"

namespace tslam::hal::ros2 {

inline constexpr const char* kCdrEncoding = "cdr";
inline constexpr const char* kRos2MsgSchemaEncoding = "ros2msg";
inline constexpr const char* kPointCloud2Type = "sensor_msgs/msg/PointCloud2";
inline constexpr const char* kRgbdType = "realsense2_camera_msgs/msg/RGBD";
inline constexpr const char* kVelodynePacketType = "velodyne_msgs/msg/VelodynePacket";
inline constexpr std::size_t kVelodynePacketBytes = 1206;

// The ros2msg schema text of a type above; throws std::invalid_argument for others.
const std::string& messageDefinition(std::string_view type);

// A scan as PointCloud2 in its sensor frame: float32 x y z intensity, uint16
// ring, float32 time (s after the header stamp, the sweep's start), 22-byte
// points, unorganised (height 1). toLidarScan reads it back exactly.
std::vector<std::uint8_t> encodePointCloud2(const LidarScan& scan, const std::string& frame_id);
// The inverse of the above for a cloud in exactly that layout, every point
// kept (non-finite ones too, as the sensor gave them); nullopt for another
// layout (read those with toLidarScan).
std::optional<LidarScan> scanInOurLayout(const PointCloud2& cloud);
// Plain x y z points (a map), float32.
std::vector<std::uint8_t> encodePointCloud2(Time stamp, const std::string& frame_id,
                                            std::span<const Eigen::Vector3f> points);

// An aligned colour + depth frame as realsense2_camera_msgs/msg/RGBD: rgb8
// colour, 16UC1 depth in millimetres (REP 118), one CameraInfo for both
// (depth is registered to colour). A depth scale other than 1 mm is
// converted to millimetres (rounded; beyond 65.535 m saturates).
std::vector<std::uint8_t> encodeRgbd(const RgbdFrame& frame, const std::string& frame_id);

// A VLP-16 datagram as velodyne_msgs/msg/VelodynePacket (its receive stamp,
// uint8[1206]); throws std::invalid_argument for a datagram of another size.
std::vector<std::uint8_t> encodeVelodynePacket(const LidarPacket& packet);
// Throws CdrError on a message of another layout.
LidarPacket decodeVelodynePacket(std::span<const std::uint8_t> cdr);

}  // namespace tslam::hal::ros2
