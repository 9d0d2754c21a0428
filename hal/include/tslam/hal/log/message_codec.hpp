#pragma once
// How each sensor message is stored in the field log (docs/formats.md):
// small messages as JSON with a JSON Schema per channel (viewers such as
// Foxglove plot them without our code), LIDAR scans and RGB-D frames as ROS 2
// messages in CDR with their ros2msg schema (sensor_msgs/msg/PointCloud2,
// realsense2_camera_msgs/msg/RGBD), LIDAR packets as the sensor's own bytes.
// Logs written before the ROS 2 encodings (scans and frames in our binary
// layouts) still decode. The message stamp is the record's log_time.
#include <Eigen/Geometry>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tslam/hal/log/mcap_types.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::hal::log {

inline constexpr const char* kJsonEncoding = "json";
// The encoding of LIDAR scans, packets and RGB-D frames in logs written before
// they were ROS 2 messages (decodeMessage still reads them).
inline constexpr const char* kBinaryEncoding = "x-tslam-binary";

// A channel and its schema as the recorder declares them.
struct ChannelSpec {
  std::string topic;
  std::string message_encoding;
  Schema schema;  // id 0: the writer assigns one
};

// One spec per alternative of SensorMessage, by variant index.
inline constexpr std::size_t kSensorKinds = std::variant_size_v<SensorMessage>;
const ChannelSpec& sensorChannelSpec(std::size_t variant_index);
// The variant index whose channel has this topic and encoding, if any.
std::optional<std::size_t> sensorKindOf(const Channel& channel);

std::vector<std::uint8_t> encodeMessage(const SensorMessage& message);
// The inverse of encodeMessage. Throws LogError (prefixed by `where`) on data
// that does not fit the layout.
SensorMessage decodeMessage(std::size_t variant_index, std::span<const std::uint8_t> data, Time stamp,
                            const std::string& where);
// A record of a sensor channel in any encoding we have written (older logs
// included); throws LogError for another channel or undecodable data.
SensorMessage decodeMessage(const Channel& channel, std::span<const std::uint8_t> data, Time stamp,
                            const std::string& where);

// Channels the pipeline logs beside the sensor streams (poses, health,
// door events): any JSON object with its JSON Schema.
ChannelSpec jsonChannelSpec(std::string topic, std::string schema_name, std::string json_schema);
// A pose T_<parent>_<child> as foxglove.PoseInFrame (timestamp, frame_id,
// pose), with child_frame_id and the lossless 3x4 matrix beside it.
ChannelSpec poseChannelSpec(std::string topic);
std::string poseJson(Time stamp, const Eigen::Isometry3d& T_parent_child, const std::string& parent_frame,
                     const std::string& child_frame);
// The health of every stream.
ChannelSpec healthChannelSpec(std::string topic = "/health");
std::string healthJson(Time stamp, const std::vector<StreamHealth>& streams);

}  // namespace tslam::hal::log
