#pragma once
// How each sensor message is stored in the field log (docs/formats.md):
// small messages as JSON with a JSON Schema per channel (viewers such as
// Foxglove plot them without our code), big ones (LIDAR scans and packets,
// RGB-D frames) in compact little-endian binary layouts described by an
// "x-tslam-layout" schema. The message stamp is the record's log_time.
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
inline constexpr const char* kBinaryEncoding = "x-tslam-binary";
inline constexpr const char* kLayoutSchemaEncoding = "x-tslam-layout";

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
// Throws LogError (prefixed by `where`) on data that does not fit the layout.
SensorMessage decodeMessage(std::size_t variant_index, std::span<const std::uint8_t> data, Time stamp,
                            const std::string& where);

// Channels the pipeline logs beside the sensor streams (poses, health,
// door events): any JSON object with its JSON Schema.
ChannelSpec jsonChannelSpec(std::string topic, std::string schema_name, std::string json_schema);
// A pose T_<parent>_<child> with a Foxglove-compatible stamp/position/orientation.
ChannelSpec poseChannelSpec(std::string topic);
std::string poseJson(Time stamp, const Eigen::Isometry3d& T_parent_child, const std::string& parent_frame,
                     const std::string& child_frame);
// The health of every stream.
ChannelSpec healthChannelSpec(std::string topic = "/health");
std::string healthJson(Time stamp, const std::vector<StreamHealth>& streams);

}  // namespace tslam::hal::log
