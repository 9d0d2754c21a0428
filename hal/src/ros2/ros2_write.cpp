#include "tslam/hal/ros2/ros2_write.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

#include "tslam/hal/ros2/cdr.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"

namespace tslam::hal::ros2 {

namespace {

// Each type's own fields, as in its .msg file (comments and constants left out).
const std::map<std::string, std::string, std::less<>>& ownFields() {
  static const std::map<std::string, std::string, std::less<>> fields = {
      {"builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"},
      {"std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"},
      {"sensor_msgs/PointField", "string name\nuint32 offset\nuint8 datatype\nuint32 count\n"},
      {"sensor_msgs/PointCloud2",
       "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\nbool is_bigendian\n"
       "uint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n"},
      {"sensor_msgs/Image",
       "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\n"
       "uint8[] data\n"},
      {"sensor_msgs/RegionOfInterest",
       "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"},
      {"sensor_msgs/CameraInfo",
       "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\n"
       "float64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n"},
      {"velodyne_msgs/VelodynePacket", "builtin_interfaces/Time stamp\nuint8[1206] data\n"},
      {"realsense2_camera_msgs/RGBD",
       "std_msgs/Header header\nsensor_msgs/CameraInfo rgb_camera_info\nsensor_msgs/CameraInfo depth_camera_info\n"
       "sensor_msgs/Image rgb\nsensor_msgs/Image depth\n"},
  };
  return fields;
}

// The types a definition refers to, depth first, each once.
void collectDependencies(const std::string& fields, std::vector<std::string>& out) {
  std::size_t at = 0;
  while (at < fields.size()) {
    const std::size_t end = fields.find('\n', at);
    std::string type = fields.substr(at, fields.find(' ', at) - at);
    at = end + 1;
    type = type.substr(0, type.find('['));
    if (type.find('/') == std::string::npos || std::find(out.begin(), out.end(), type) != out.end()) continue;
    out.push_back(type);
    collectDependencies(ownFields().find(type)->second, out);
  }
}

std::string buildDefinition(std::string_view type) {
  std::string short_type(type);
  if (const auto msg = short_type.find("/msg/"); msg != std::string::npos) short_type.erase(msg, 4);
  const auto own = ownFields().find(short_type);
  if (own == ownFields().end()) throw std::invalid_argument("no ros2msg definition for " + std::string(type));
  std::string text = own->second;
  std::vector<std::string> dependencies;
  collectDependencies(own->second, dependencies);
  for (const std::string& d : dependencies)
    text += std::string(80, '=') + "\nMSG: " + d + "\n" + ownFields().find(d)->second;
  return text;
}


// builtin_interfaces/Time: whole seconds (floor) and nanoseconds 0..999999999.
void writeTime(CdrWriter& w, Time stamp) {
  const SecondsNanoseconds t = splitSeconds(stamp);
  w.write<std::int32_t>(static_cast<std::int32_t>(t.sec));
  w.write<std::uint32_t>(static_cast<std::uint32_t>(t.nsec));
}

void writeHeader(CdrWriter& w, Time stamp, const std::string& frame_id) {
  writeTime(w, stamp);
  w.writeString(frame_id);
}

struct FieldLayout {
  const char* name;
  std::uint32_t offset;
  PointFieldType type;
};

constexpr FieldLayout kFields[] = {{"x", 0, PointFieldType::float32},         {"y", 4, PointFieldType::float32},
                                   {"z", 8, PointFieldType::float32},         {"intensity", 12, PointFieldType::float32},
                                   {"ring", 16, PointFieldType::uint16},      {"time", 18, PointFieldType::float32}};
constexpr std::uint32_t kStep = 22;

void writeCloud(CdrWriter& w, Time stamp, const std::string& frame_id, std::span<const FieldLayout> fields,
                std::uint32_t point_step, std::size_t points, std::span<const std::uint8_t> data) {
  writeHeader(w, stamp, frame_id);
  w.write<std::uint32_t>(1);
  w.write<std::uint32_t>(static_cast<std::uint32_t>(points));
  w.writeSequenceLength(fields.size());
  for (const FieldLayout& f : fields) {
    w.writeString(f.name);
    w.write<std::uint32_t>(f.offset);
    w.write<std::uint8_t>(static_cast<std::uint8_t>(f.type));
    w.write<std::uint32_t>(1);
  }
  w.writeBool(false);
  w.write<std::uint32_t>(point_step);
  w.write<std::uint32_t>(static_cast<std::uint32_t>(point_step * points));
  w.writeByteSequence(data);
  w.writeBool(false);  // is_dense: no promise that every point is finite
}

void writeCameraInfo(CdrWriter& w, Time stamp, const std::string& frame_id, const CameraIntrinsics& K) {
  writeHeader(w, stamp, frame_id);
  w.write<std::uint32_t>(static_cast<std::uint32_t>(K.height));
  w.write<std::uint32_t>(static_cast<std::uint32_t>(K.width));
  w.writeString("plumb_bob");
  const double d[5] = {0, 0, 0, 0, 0};  // the frames are rectified
  w.writeSequence<double>(d);
  const double k[9] = {K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1};
  const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double p[12] = {K.fx, 0, K.cx, 0, 0, K.fy, K.cy, 0, 0, 0, 1, 0};
  w.writeArray(k);
  w.writeArray(r);
  w.writeArray(p);
  w.write<std::uint32_t>(0);
  w.write<std::uint32_t>(0);
  for (int i = 0; i < 4; ++i) w.write<std::uint32_t>(0);  // roi: the full image
  w.writeBool(false);
}

void writeImage(CdrWriter& w, Time stamp, const std::string& frame_id, const CameraIntrinsics& K,
                const char* encoding, std::uint32_t pixel_bytes, std::span<const std::uint8_t> data) {
  writeHeader(w, stamp, frame_id);
  w.write<std::uint32_t>(static_cast<std::uint32_t>(K.height));
  w.write<std::uint32_t>(static_cast<std::uint32_t>(K.width));
  w.writeString(encoding);
  w.write<std::uint8_t>(0);
  w.write<std::uint32_t>(static_cast<std::uint32_t>(K.width) * pixel_bytes);
  w.writeByteSequence(data);
}

std::vector<std::uint16_t> depthInMillimetres(const RgbdFrame& frame) {
  constexpr double kMillimetre = 0.001;
  if (frame.intrinsics.depth_scale_m == kMillimetre) return frame.depth;
  std::vector<std::uint16_t> mm(frame.depth.size());
  const double factor = frame.intrinsics.depth_scale_m / kMillimetre;
  for (std::size_t i = 0; i < mm.size(); ++i)
    mm[i] = static_cast<std::uint16_t>(std::min(65535.0, std::round(frame.depth[i] * factor)));
  return mm;
}

}  // namespace

const std::string& messageDefinition(std::string_view type) {
  static const std::map<std::string, std::string, std::less<>> definitions = {
      {kPointCloud2Type, buildDefinition(kPointCloud2Type)},
      {kRgbdType, buildDefinition(kRgbdType)},
      {kVelodynePacketType, buildDefinition(kVelodynePacketType)}};
  const auto it = definitions.find(type);
  if (it == definitions.end()) throw std::invalid_argument("no ros2msg definition for " + std::string(type));
  return it->second;
}

std::vector<std::uint8_t> encodePointCloud2(const LidarScan& scan, const std::string& frame_id) {
  std::vector<std::uint8_t> data(scan.points.size() * kStep);
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    const LidarPoint& p = scan.points[i];
    std::uint8_t* at = data.data() + i * kStep;
    const float xyzi[4] = {p.x, p.y, p.z, p.intensity};
    std::memcpy(at, xyzi, sizeof xyzi);
    std::memcpy(at + 16, &p.ring, 2);
    std::memcpy(at + 18, &p.time_offset_s, 4);
  }
  CdrWriter w;
  writeCloud(w, scan.stamp, frame_id, kFields, kStep, scan.points.size(), data);
  return w.take();
}

std::optional<LidarScan> scanInOurLayout(const PointCloud2& cloud) {
  if (cloud.fields.size() != std::size(kFields) || cloud.point_step != kStep || cloud.height != 1 ||
      cloud.is_bigendian || cloud.data.size() != std::size_t{kStep} * cloud.width)
    return std::nullopt;
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    const PointField& f = cloud.fields[i];
    if (f.name != kFields[i].name || f.offset != kFields[i].offset ||
        f.datatype != static_cast<std::uint8_t>(kFields[i].type) || f.count != 1)
      return std::nullopt;
  }
  LidarScan scan;
  scan.stamp = cloud.header.stamp;
  scan.points.resize(cloud.width);
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    LidarPoint& p = scan.points[i];
    const std::uint8_t* at = cloud.data.data() + i * kStep;
    std::memcpy(&p.x, at, 4);
    std::memcpy(&p.y, at + 4, 4);
    std::memcpy(&p.z, at + 8, 4);
    std::memcpy(&p.intensity, at + 12, 4);
    std::memcpy(&p.ring, at + 16, 2);
    std::memcpy(&p.time_offset_s, at + 18, 4);
  }
  return scan;
}

std::vector<std::uint8_t> encodePointCloud2(Time stamp, const std::string& frame_id,
                                            std::span<const Eigen::Vector3f> points) {
  std::vector<std::uint8_t> data(points.size() * 12);
  for (std::size_t i = 0; i < points.size(); ++i) std::memcpy(data.data() + 12 * i, points[i].data(), 12);
  CdrWriter w;
  writeCloud(w, stamp, frame_id, std::span(kFields).first(3), 12, points.size(), data);
  return w.take();
}

std::vector<std::uint8_t> encodeRgbd(const RgbdFrame& frame, const std::string& frame_id) {
  if (!frame.valid()) throw std::invalid_argument("RGB-D frame: image sizes do not match its intrinsics");
  const std::vector<std::uint16_t> depth_mm = depthInMillimetres(frame);
  CdrWriter w;
  writeHeader(w, frame.stamp, frame_id);
  writeCameraInfo(w, frame.stamp, frame_id, frame.intrinsics);
  writeCameraInfo(w, frame.stamp, frame_id, frame.intrinsics);
  writeImage(w, frame.stamp, frame_id, frame.intrinsics, "rgb8", 3, frame.rgb);
  writeImage(w, frame.stamp, frame_id, frame.intrinsics, "16UC1", 2,
             {reinterpret_cast<const std::uint8_t*>(depth_mm.data()), 2 * depth_mm.size()});
  return w.take();
}

std::vector<std::uint8_t> encodeVelodynePacket(const LidarPacket& packet) {
  if (packet.bytes.size() != kVelodynePacketBytes)
    throw std::invalid_argument("LIDAR packet of " + std::to_string(packet.bytes.size()) +
                                " bytes: a VelodynePacket holds 1206");
  CdrWriter w;
  writeTime(w, packet.stamp);
  for (const std::uint8_t b : packet.bytes) w.write<std::uint8_t>(b);
  return w.take();
}

LidarPacket decodeVelodynePacket(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  LidarPacket packet;
  const auto sec = r.read<std::int32_t>("stamp.sec");
  const auto nanosec = r.read<std::uint32_t>("stamp.nanosec");
  packet.stamp = timeFromNanoseconds(std::int64_t{sec} * 1'000'000'000 + nanosec);
  if (r.remaining() != kVelodynePacketBytes)
    r.fail("data", std::to_string(r.remaining()) + " bytes left, a VelodynePacket holds 1206");
  packet.bytes.resize(kVelodynePacketBytes);
  for (std::uint8_t& b : packet.bytes) b = r.read<std::uint8_t>("data");
  return packet;
}

}  // namespace tslam::hal::ros2
