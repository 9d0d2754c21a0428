#include "tslam/hal/log/message_codec.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "json_fields.hpp"
#include "mcap_io.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"
#include "tslam/hal/ros2/ros2_write.hpp"

namespace tslam::hal::log {

using nlohmann::json;
using detail::stampJson;
using detail::vec3Json;

namespace {

// ---- JSON helpers ---------------------------------------------------------

// JSON has no NaN: nlohmann writes null, which reads back as NaN.
double number(const json& j) { return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>(); }

Eigen::Vector3d vec3(const json& j) { return {number(j.at("x")), number(j.at("y")), number(j.at("z"))}; }

json isometryJson(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  json matrix = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) matrix.push_back(T.matrix()(r, c));
  return {{"position", vec3Json(T.translation())},
          {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}},
          {"matrix", matrix}};
}

// Lossless: the 3x4 matrix, not the quaternion (which is for viewers).
Eigen::Isometry3d isometry(const json& j) {
  const json& m = j.at("matrix");
  if (!m.is_array() || m.size() != 12) throw std::invalid_argument("matrix must hold 12 numbers");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = number(m.at(static_cast<std::size_t>(4 * r + c)));
  return T;
}

std::vector<std::uint8_t> dumpJson(const json& j) {
  const std::string text = j.dump();
  return {text.begin(), text.end()};
}

// ---- JSON Schema helpers --------------------------------------------------

json numberSchema(const char* description) { return {{"type", "number"}, {"description", description}}; }
json integerSchema(const char* description) { return {{"type", "integer"}, {"description", description}}; }
json objectSchema(json properties) {
  json required = json::array();
  for (const auto& [key, value] : properties.items()) required.push_back(key);
  return {{"type", "object"}, {"properties", std::move(properties)}, {"required", std::move(required)}};
}
json timeSchema() {
  return objectSchema({{"sec", integerSchema("whole seconds of the sensor clock")},
                       {"nsec", integerSchema("nanoseconds, 0..999999999")}});
}
json vec3Schema(const char* unit) {
  return objectSchema({{"x", numberSchema(unit)}, {"y", numberSchema(unit)}, {"z", numberSchema(unit)}});
}
json isometrySchema() {
  return objectSchema(
      {{"position", vec3Schema("m")},
       {"orientation",
        objectSchema(
            {{"x", numberSchema("")}, {"y", numberSchema("")}, {"z", numberSchema("")}, {"w", numberSchema("")}})},
       {"matrix",
        {{"type", "array"}, {"items", {{"type", "number"}}}, {"description", "3x4 [R|t], row-major (lossless)"}}}});
}

ChannelSpec jsonSpec(std::string topic, std::string name, const json& properties) {
  json schema = objectSchema(properties);
  schema["title"] = name;
  return jsonChannelSpec(std::move(topic), std::move(name), schema.dump(2));
}


ChannelSpec specOf(std::type_identity<EncoderTicks>) {
  return jsonSpec("/encoders", "tslam.EncoderTicks",
                  {{"stamp", timeSchema()},
                   {"wheel_count", integerSchema("wheels sampled")},
                   {"position_ticks",
                    {{"type", "array"}, {"items", {{"type", "integer"}}}, {"description", "cumulative counts"}}}});
}
ChannelSpec specOf(std::type_identity<ImuSample>) {
  return jsonSpec("/imu", "tslam.ImuSample",
                  {{"stamp", timeSchema()},
                   {"angular_velocity_rad_s", vec3Schema("rad/s, IMU frame")},
                   {"linear_acceleration_m_s2", vec3Schema("m/s^2 specific force, IMU frame")}});
}
ChannelSpec ros2Spec(std::string topic, const char* type) {
  return {std::move(topic), ros2::kCdrEncoding,
          Schema{0, type, ros2::kRos2MsgSchemaEncoding, ros2::messageDefinition(type)}};
}

// LIDAR and camera as ROS 2 messages, which viewers decode from their schema.
ChannelSpec specOf(std::type_identity<LidarScan>) { return ros2Spec("/lidar", ros2::kPointCloud2Type); }
ChannelSpec specOf(std::type_identity<LidarPacket>) { return ros2Spec("/lidar_packets", ros2::kVelodynePacketType); }
ChannelSpec specOf(std::type_identity<RgbdFrame>) { return ros2Spec("/camera", ros2::kRgbdType); }

// Logs written before the ROS 2 encodings: the same topics in our binary layouts.
const std::size_t kLidarScanKind = SensorMessage(LidarScan{}).index();
const std::size_t kLidarPacketKind = SensorMessage(LidarPacket{}).index();
const std::size_t kRgbdFrameKind = SensorMessage(RgbdFrame{}).index();
bool isLegacyBinary(std::size_t kind, const Channel& channel) {
  return (kind == kLidarScanKind || kind == kLidarPacketKind || kind == kRgbdFrameKind) &&
         channel.message_encoding == kBinaryEncoding && channel.topic == sensorChannelSpec(kind).topic;
}
ChannelSpec specOf(std::type_identity<RadiationReading>) {
  return jsonSpec("/radiation", "tslam.RadiationReading",
                  {{"stamp", timeSchema()},
                   {"counts", integerSchema("counts over the interval ending at stamp")},
                   {"interval_s", numberSchema("s")},
                   {"dose_rate_uSv_h", numberSchema("uSv/h")}});
}
ChannelSpec specOf(std::type_identity<GpioEdgeEvent>) {
  return jsonSpec("/gpio", "tslam.GpioEdgeEvent",
                  {{"stamp", timeSchema()},
                   {"line", integerSchema("GPIO line offset")},
                   {"edge", {{"type", "string"}, {"enum", {"rising", "falling"}}}}});
}
ChannelSpec specOf(std::type_identity<LandmarkEvent>) {
  return jsonSpec("/landmarks", "tslam.LandmarkEvent",
                  {{"stamp", timeSchema()},
                   {"landmark_id", {{"type", "string"}}},
                   {"T_robot_landmark", isometrySchema()},
                   {"confidence", numberSchema("0..1")}});
}
ChannelSpec specOf(std::type_identity<OdometryPose>) {
  return jsonSpec("/odometry", "tslam.OdometryPose",
                  {{"stamp", timeSchema()},
                   {"T_odom_robot", isometrySchema()},
                   {"linear_velocity_m_s", vec3Schema("m/s, robot frame")},
                   {"angular_velocity_rad_s", vec3Schema("rad/s, robot frame")},
                   {"velocity_known", {{"type", "boolean"}}}});
}

template <std::size_t... I>
std::vector<ChannelSpec> makeSensorSpecs(std::index_sequence<I...>) {
  return {specOf(std::type_identity<std::variant_alternative_t<I, SensorMessage>>{})...};
}

// ---- binary layouts -------------------------------------------------------

constexpr std::size_t kPointBytes = 4 * 4 + 2 + 4;

struct Encode {
  std::vector<std::uint8_t> operator()(const EncoderTicks& m) const {
    json ticks = json::array();
    for (std::size_t i = 0; i < std::min<std::size_t>(m.wheel_count, EncoderTicks::kMaxWheels); ++i)
      ticks.push_back(m.position_ticks[i]);
    return dumpJson({{"stamp", stampJson(m.stamp)}, {"wheel_count", m.wheel_count}, {"position_ticks", ticks}});
  }
  std::vector<std::uint8_t> operator()(const ImuSample& m) const {
    return dumpJson({{"stamp", stampJson(m.stamp)},
                     {"angular_velocity_rad_s", vec3Json(m.angular_velocity_rad_s)},
                     {"linear_acceleration_m_s2", vec3Json(m.linear_acceleration_m_s2)}});
  }
  std::vector<std::uint8_t> operator()(const LidarScan& m) const { return ros2::encodePointCloud2(m, "lidar"); }
  std::vector<std::uint8_t> operator()(const LidarPacket& m) const {
    if (m.bytes.size() != ros2::kVelodynePacketBytes)
      throw LogError("LIDAR packet of " + std::to_string(m.bytes.size()) + " bytes: the log holds VLP-16 datagrams (1206)");
    return ros2::encodeVelodynePacket(m);
  }
  std::vector<std::uint8_t> operator()(const RgbdFrame& m) const {
    if (!m.valid()) throw LogError("RGB-D frame with image sizes that do not match its intrinsics");
    return ros2::encodeRgbd(m, "camera");
  }
  std::vector<std::uint8_t> operator()(const RadiationReading& m) const {
    return dumpJson({{"stamp", stampJson(m.stamp)},
                     {"counts", m.counts},
                     {"interval_s", m.interval_s},
                     {"dose_rate_uSv_h", m.dose_rate_uSv_h}});
  }
  std::vector<std::uint8_t> operator()(const GpioEdgeEvent& m) const {
    return dumpJson(
        {{"stamp", stampJson(m.stamp)}, {"line", m.line}, {"edge", m.edge == Edge::rising ? "rising" : "falling"}});
  }
  std::vector<std::uint8_t> operator()(const LandmarkEvent& m) const {
    return dumpJson({{"stamp", stampJson(m.stamp)},
                     {"landmark_id", m.landmark_id},
                     {"T_robot_landmark", isometryJson(m.T_robot_landmark)},
                     {"confidence", m.confidence}});
  }
  std::vector<std::uint8_t> operator()(const OdometryPose& m) const {
    return dumpJson({{"stamp", stampJson(m.stamp)},
                     {"T_odom_robot", isometryJson(m.T_odom_robot)},
                     {"linear_velocity_m_s", vec3Json(m.linear_velocity_m_s)},
                     {"angular_velocity_rad_s", vec3Json(m.angular_velocity_rad_s)},
                     {"velocity_known", m.velocity_known}});
  }
};

EncoderTicks fromJson(std::type_identity<EncoderTicks>, const json& j, Time stamp) {
  EncoderTicks m{stamp, j.at("wheel_count").get<std::uint8_t>(), {}};
  const json& ticks = j.at("position_ticks");
  if (m.wheel_count > EncoderTicks::kMaxWheels || ticks.size() != m.wheel_count)
    throw std::invalid_argument("position_ticks must hold wheel_count (<= 4) counts");
  for (std::size_t i = 0; i < ticks.size(); ++i) m.position_ticks[i] = ticks[i].get<std::int64_t>();
  return m;
}
ImuSample fromJson(std::type_identity<ImuSample>, const json& j, Time stamp) {
  return {stamp, vec3(j.at("angular_velocity_rad_s")), vec3(j.at("linear_acceleration_m_s2"))};
}
RadiationReading fromJson(std::type_identity<RadiationReading>, const json& j, Time stamp) {
  return {stamp, j.at("counts").get<std::uint32_t>(), number(j.at("interval_s")), number(j.at("dose_rate_uSv_h"))};
}
GpioEdgeEvent fromJson(std::type_identity<GpioEdgeEvent>, const json& j, Time stamp) {
  const std::string edge = j.at("edge").get<std::string>();
  if (edge != "rising" && edge != "falling") throw std::invalid_argument("edge must be rising or falling");
  return {stamp, j.at("line").get<std::uint32_t>(), edge == "rising" ? Edge::rising : Edge::falling};
}
LandmarkEvent fromJson(std::type_identity<LandmarkEvent>, const json& j, Time stamp) {
  return {stamp, j.at("landmark_id").get<std::string>(), isometry(j.at("T_robot_landmark")),
          number(j.at("confidence"))};
}
OdometryPose fromJson(std::type_identity<OdometryPose>, const json& j, Time stamp) {
  return {stamp, isometry(j.at("T_odom_robot")), vec3(j.at("linear_velocity_m_s")),
          vec3(j.at("angular_velocity_rad_s")), j.at("velocity_known").get<bool>()};
}

LidarScan decodeScan(detail::ByteReader& r, Time stamp) {
  LidarScan scan{stamp, {}};
  const auto count = r.get<std::uint32_t>();
  if (r.remaining() != std::uint64_t{count} * kPointBytes) r.fail("scan size does not match its point count");
  scan.points.resize(count);
  for (LidarPoint& p : scan.points) {
    p.x = r.get<float>();
    p.y = r.get<float>();
    p.z = r.get<float>();
    p.intensity = r.get<float>();
    p.ring = r.get<std::uint16_t>();
    p.time_offset_s = r.get<float>();
  }
  return scan;
}

RgbdFrame decodeFrame(detail::ByteReader& r, Time stamp) {
  RgbdFrame f;
  f.stamp = stamp;
  CameraIntrinsics& k = f.intrinsics;
  k.width = r.get<std::int32_t>();
  k.height = r.get<std::int32_t>();
  for (double* v : {&k.fx, &k.fy, &k.cx, &k.cy, &k.depth_scale_m}) *v = r.get<double>();
  const auto rgb_bytes = r.get<std::uint32_t>();
  const auto depth_count = r.get<std::uint32_t>();
  if (r.remaining() != std::uint64_t{rgb_bytes} + 2ull * depth_count) r.fail("frame size does not match its header");
  const auto rgb = r.bytes(rgb_bytes);
  f.rgb.assign(rgb.begin(), rgb.end());
  f.depth.resize(depth_count);
  std::memcpy(f.depth.data(), r.bytes(2ull * depth_count).data(), 2ull * depth_count);
  return f;
}

}  // namespace

const ChannelSpec& sensorChannelSpec(std::size_t variant_index) {
  static const std::vector<ChannelSpec> specs = makeSensorSpecs(std::make_index_sequence<kSensorKinds>{});
  return specs.at(variant_index);
}

std::optional<std::size_t> sensorKindOf(const Channel& channel) {
  for (std::size_t i = 0; i < kSensorKinds; ++i) {
    const ChannelSpec& spec = sensorChannelSpec(i);
    if (spec.topic == channel.topic && spec.message_encoding == channel.message_encoding) return i;
  }
  for (const std::size_t kind : {kLidarScanKind, kLidarPacketKind, kRgbdFrameKind})
    if (isLegacyBinary(kind, channel)) return kind;
  return std::nullopt;
}

std::vector<std::uint8_t> encodeMessage(const SensorMessage& message) { return std::visit(Encode{}, message); }

namespace {


// The ROS 2 messages back as ours, stamped with the record's log_time (which
// the recorder set to the message stamp).
LidarScan fromCdr(std::type_identity<LidarScan>, std::span<const std::uint8_t> data, Time stamp) {
  const ros2::PointCloud2 cloud = ros2::decodePointCloud2(data);
  std::optional<LidarScan> ours = ros2::scanInOurLayout(cloud);
  LidarScan scan = ours ? std::move(*ours) : ros2::toLidarScan(cloud).scan;
  scan.stamp = stamp;
  return scan;
}
LidarPacket fromCdr(std::type_identity<LidarPacket>, std::span<const std::uint8_t> data, Time stamp) {
  LidarPacket packet = ros2::decodeVelodynePacket(data);
  packet.stamp = stamp;
  return packet;
}
RgbdFrame fromCdr(std::type_identity<RgbdFrame>, std::span<const std::uint8_t> data, Time stamp) {
  const ros2::RgbdMsg m = ros2::decodeRgbd(data);
  RgbdFrame frame = ros2::toRgbdFrame(m.rgb_info, m.rgb, m.depth);
  frame.stamp = stamp;
  return frame;
}

template <class T>
SensorMessage decodeAs(std::span<const std::uint8_t> data, Time stamp, const std::string& where) {
  const ChannelSpec& spec = sensorChannelSpec(SensorMessage(T{}).index());
  if constexpr (requires { fromCdr(std::type_identity<T>{}, data, stamp); }) {
    try {
      return fromCdr(std::type_identity<T>{}, data, stamp);
    } catch (const ros2::CdrError& e) {
      throw LogError(where + ": bad " + spec.schema.name + ": " + e.what());
    }
  } else {
    try {
      return fromJson(std::type_identity<T>{}, json::parse(data.begin(), data.end()), stamp);
    } catch (const std::exception& e) {
      throw LogError(where + ": bad " + spec.schema.name + " JSON: " + e.what());
    }
  }
}

template <std::size_t... I>
SensorMessage decodeIndex(std::size_t index, std::span<const std::uint8_t> data, Time stamp, const std::string& where,
                          std::index_sequence<I...>) {
  using Decoder = SensorMessage (*)(std::span<const std::uint8_t>, Time, const std::string&);
  static constexpr Decoder decoders[] = {&decodeAs<std::variant_alternative_t<I, SensorMessage>>...};
  return decoders[index](data, stamp, where);
}

}  // namespace

SensorMessage decodeMessage(std::size_t variant_index, std::span<const std::uint8_t> data, Time stamp,
                            const std::string& where) {
  if (variant_index >= kSensorKinds) throw LogError(where + ": no sensor stream " + std::to_string(variant_index));
  return decodeIndex(variant_index, data, stamp, where, std::make_index_sequence<kSensorKinds>{});
}

SensorMessage decodeMessage(const Channel& channel, std::span<const std::uint8_t> data, Time stamp,
                            const std::string& where) {
  const auto kind = sensorKindOf(channel);
  if (!kind) throw LogError(where + ": " + channel.topic + " (" + channel.message_encoding + ") is no sensor stream");
  if (!isLegacyBinary(*kind, channel)) return decodeMessage(*kind, data, stamp, where);
  if (*kind == kLidarPacketKind) return LidarPacket{stamp, {data.begin(), data.end()}};
  detail::ByteReader r(data, where + ": bad " + (*kind == kLidarScanKind ? "tslam.LidarScan" : "tslam.RgbdFrame"));
  if (*kind == kLidarScanKind) return decodeScan(r, stamp);
  return decodeFrame(r, stamp);
}

ChannelSpec jsonChannelSpec(std::string topic, std::string schema_name, std::string json_schema) {
  return {std::move(topic), kJsonEncoding, Schema{0, std::move(schema_name), "jsonschema", std::move(json_schema)}};
}

ChannelSpec poseChannelSpec(std::string topic) {
  return jsonSpec(std::move(topic), "foxglove.PoseInFrame",
                  {{"timestamp", timeSchema()},
                   {"frame_id", {{"type", "string"}, {"description", "parent frame"}}},
                   {"child_frame_id", {{"type", "string"}}},
                   {"pose", isometrySchema()}});
}

std::string poseJson(Time stamp, const Eigen::Isometry3d& T_parent_child, const std::string& parent_frame,
                     const std::string& child_frame) {
  return json{{"timestamp", stampJson(stamp)},
              {"frame_id", parent_frame},
              {"child_frame_id", child_frame},
              {"pose", isometryJson(T_parent_child)}}
      .dump();
}

ChannelSpec healthChannelSpec(std::string topic) {
  const json stream = objectSchema({{"stream", {{"type", "string"}}},
                                    {"state", {{"type", "string"}, {"enum", {"ok", "stale", "disconnected"}}}},
                                    {"reason", {{"type", "string"}}},
                                    {"messages", integerSchema("delivered since open")},
                                    {"garbage", integerSchema("undecodable inputs discarded")}});
  return jsonSpec(std::move(topic), "tslam.Health",
                  {{"stamp", timeSchema()}, {"streams", {{"type", "array"}, {"items", stream}}}});
}

std::string healthJson(Time stamp, const std::vector<StreamHealth>& streams) {
  json list = json::array();
  for (const StreamHealth& s : streams)
    list.push_back({{"stream", s.stream},
                    {"state", toString(s.health.state)},
                    {"reason", s.health.reason},
                    {"messages", s.health.messages},
                    {"garbage", s.health.garbage}});
  return json{{"stamp", stampJson(stamp)}, {"streams", list}}.dump();
}

}  // namespace tslam::hal::log
