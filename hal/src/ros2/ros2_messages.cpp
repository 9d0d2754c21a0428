#include "tslam/hal/ros2/ros2_messages.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace tslam::hal::ros2 {

namespace {

Header readHeader(CdrReader& r) {
  Header h;
  const auto sec = r.read<std::int32_t>("header.stamp.sec");
  const auto nanosec = r.read<std::uint32_t>("header.stamp.nanosec");
  if (nanosec >= 1'000'000'000u) r.fail("header.stamp.nanosec", std::to_string(nanosec) + " is not below 1e9");
  h.stamp = timeFromNanoseconds(std::int64_t{sec} * 1'000'000'000 + nanosec);
  h.frame_id = r.readString("header.frame_id");
  return h;
}

Eigen::Vector3d readVector3(CdrReader& r, const char* field) {
  const double x = r.read<double>(field);
  const double y = r.read<double>(field);
  return {x, y, r.read<double>(field)};
}

// geometry_msgs/msg/Quaternion: x, y, z, w. A zero quaternion (some drivers'
// "unknown") becomes the identity; others are normalised.
Eigen::Quaterniond readQuaternion(CdrReader& r, const char* field) {
  const Eigen::Vector3d xyz = readVector3(r, field);
  const double w = r.read<double>(field);
  Eigen::Quaterniond q(w, xyz.x(), xyz.y(), xyz.z());
  if (!(q.norm() > 1e-9)) return Eigen::Quaterniond::Identity();
  return q.normalized();
}

void skipDoubles(CdrReader& r, int n, const char* field) {
  for (int i = 0; i < n; ++i) r.read<double>(field);
}

ImageMsg readImage(CdrReader& r) {
  ImageMsg m;
  m.header = readHeader(r);
  m.height = r.read<std::uint32_t>("image.height");
  m.width = r.read<std::uint32_t>("image.width");
  m.encoding = r.readString("image.encoding");
  m.is_bigendian = r.read<std::uint8_t>("image.is_bigendian") != 0;
  m.step = r.read<std::uint32_t>("image.step");
  const auto data = r.readByteSequence("image.data");
  m.data.assign(data.begin(), data.end());
  return m;
}

CameraInfoMsg readCameraInfo(CdrReader& r) {
  CameraInfoMsg m;
  m.header = readHeader(r);
  m.height = r.read<std::uint32_t>("camera_info.height");
  m.width = r.read<std::uint32_t>("camera_info.width");
  m.distortion_model = r.readString("camera_info.distortion_model");
  m.d = r.readSequence<double>("camera_info.d");
  r.readArray("camera_info.k", m.k);
  skipDoubles(r, 9 + 12, "camera_info.r, p");
  r.read<std::uint32_t>("camera_info.binning_x");
  r.read<std::uint32_t>("camera_info.binning_y");
  for (int i = 0; i < 4; ++i) r.read<std::uint32_t>("camera_info.roi");
  r.readBool("camera_info.roi.do_rectify");
  return m;
}

// Row `row` of an image with `row_bytes` meaningful bytes per row.
std::span<const std::uint8_t> imageRow(const ImageMsg& image, std::uint32_t row, std::size_t row_bytes) {
  return std::span(image.data).subspan(std::size_t{row} * image.step, row_bytes);
}

void requireImage(const ImageMsg& image, const CameraInfoMsg& info, std::size_t pixel_bytes, const char* what) {
  if (image.width != info.width || image.height != info.height)
    throw CdrError(std::string(what) + " image is " + std::to_string(image.width) + "x" +
                   std::to_string(image.height) + ", its CameraInfo " + std::to_string(info.width) + "x" +
                   std::to_string(info.height) + " (depth must be registered to colour)");
  const std::size_t row_bytes = std::size_t{image.width} * pixel_bytes;
  if (image.step < row_bytes || (image.height > 0 && image.data.size() < std::size_t{image.step} * image.height))
    throw CdrError(std::string(what) + " image data shorter than its step * height");
  if (image.is_bigendian && pixel_bytes > 1) throw CdrError(std::string(what) + " image is big-endian");
}

}  // namespace

std::size_t pointFieldSize(std::uint8_t datatype) noexcept {
  switch (static_cast<PointFieldType>(datatype)) {
    case PointFieldType::int8:
    case PointFieldType::uint8: return 1;
    case PointFieldType::int16:
    case PointFieldType::uint16: return 2;
    case PointFieldType::int32:
    case PointFieldType::uint32:
    case PointFieldType::float32: return 4;
    case PointFieldType::float64: return 8;
  }
  return 0;
}

PointCloud2 decodePointCloud2(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  PointCloud2 c;
  c.header = readHeader(r);
  c.height = r.read<std::uint32_t>("height");
  c.width = r.read<std::uint32_t>("width");
  const std::uint32_t n = r.readSequenceLength("fields", 13);  // name, offset, datatype, count
  for (std::uint32_t i = 0; i < n; ++i) {
    PointField f;
    f.name = r.readString("fields.name");
    f.offset = r.read<std::uint32_t>("fields.offset");
    f.datatype = r.read<std::uint8_t>("fields.datatype");
    f.count = r.read<std::uint32_t>("fields.count");
    c.fields.push_back(std::move(f));
  }
  c.is_bigendian = r.readBool("is_bigendian");
  c.point_step = r.read<std::uint32_t>("point_step");
  c.row_step = r.read<std::uint32_t>("row_step");
  const auto data = r.readByteSequence("data");
  c.data.assign(data.begin(), data.end());
  c.is_dense = r.readBool("is_dense");
  return c;
}

LaserScanMsg decodeLaserScan(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  LaserScanMsg s;
  s.header = readHeader(r);
  s.angle_min = r.read<float>("angle_min");
  s.angle_max = r.read<float>("angle_max");
  s.angle_increment = r.read<float>("angle_increment");
  s.time_increment = r.read<float>("time_increment");
  s.scan_time = r.read<float>("scan_time");
  s.range_min = r.read<float>("range_min");
  s.range_max = r.read<float>("range_max");
  s.ranges = r.readSequence<float>("ranges");
  s.intensities = r.readSequence<float>("intensities");
  return s;
}

ImuMsg decodeImu(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  ImuMsg m;
  m.header = readHeader(r);
  readQuaternion(r, "orientation");  // not used: the EKF integrates the rates
  skipDoubles(r, 9, "orientation_covariance");
  m.sample.angular_velocity_rad_s = readVector3(r, "angular_velocity");
  skipDoubles(r, 9, "angular_velocity_covariance");
  m.sample.linear_acceleration_m_s2 = readVector3(r, "linear_acceleration");
  skipDoubles(r, 9, "linear_acceleration_covariance");
  m.sample.stamp = m.header.stamp;
  return m;
}

OdometryMsg decodeOdometry(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  OdometryMsg m;
  m.header = readHeader(r);
  m.child_frame_id = r.readString("child_frame_id");
  const Eigen::Vector3d position = readVector3(r, "pose.pose.position");
  const Eigen::Quaterniond orientation = readQuaternion(r, "pose.pose.orientation");
  skipDoubles(r, 36, "pose.covariance");
  m.pose.linear_velocity_m_s = readVector3(r, "twist.twist.linear");
  m.pose.angular_velocity_rad_s = readVector3(r, "twist.twist.angular");
  skipDoubles(r, 36, "twist.covariance");
  m.pose.stamp = m.header.stamp;
  m.pose.T_odom_robot.linear() = orientation.toRotationMatrix();
  m.pose.T_odom_robot.translation() = position;
  m.pose.velocity_known = true;
  return m;
}

std::vector<TransformStamped> decodeTfMessage(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  const std::uint32_t n = r.readSequenceLength("transforms", 8 + 4 + 4 + 7 * 8);
  std::vector<TransformStamped> out;
  for (std::uint32_t i = 0; i < n; ++i) {
    TransformStamped t;
    t.header = readHeader(r);
    t.child_frame_id = r.readString("transforms.child_frame_id");
    const Eigen::Vector3d translation = readVector3(r, "transforms.transform.translation");
    t.T_parent_child.linear() = readQuaternion(r, "transforms.transform.rotation").toRotationMatrix();
    t.T_parent_child.translation() = translation;
    out.push_back(std::move(t));
  }
  return out;
}

RgbdMsg decodeRgbd(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  RgbdMsg m;
  m.header = readHeader(r);
  m.rgb_info = readCameraInfo(r);
  readCameraInfo(r);  // depth_camera_info: the depth is registered to colour
  m.rgb = readImage(r);
  m.depth = readImage(r);
  return m;
}

ImageMsg decodeImage(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  return readImage(r);
}

CameraInfoMsg decodeCameraInfo(std::span<const std::uint8_t> cdr) {
  CdrReader r(cdr);
  return readCameraInfo(r);
}

bool isColourEncoding(const std::string& encoding) noexcept { return encoding == "rgb8" || encoding == "bgr8"; }
bool isDepthEncoding(const std::string& encoding) noexcept {
  return encoding == "16UC1" || encoding == "mono16" || encoding == "32FC1";
}

RgbdFrame toRgbdFrame(const CameraInfoMsg& info, const ImageMsg& rgb, const ImageMsg& depth) {
  const bool bgr = rgb.encoding == "bgr8";
  if (!isColourEncoding(rgb.encoding)) throw CdrError("colour image encoding " + rgb.encoding + " (rgb8 or bgr8 read)");
  const bool metres = depth.encoding == "32FC1";
  if (!isDepthEncoding(depth.encoding))
    throw CdrError("depth image encoding " + depth.encoding + " (16UC1 in mm or 32FC1 in m read)");
  requireImage(rgb, info, 3, "colour");
  requireImage(depth, info, metres ? 4 : 2, "depth");
  if (!(info.k[0] > 0 && info.k[4] > 0)) throw CdrError("CameraInfo K has no focal length");
  RgbdFrame f;
  f.stamp = rgb.header.stamp;
  f.intrinsics = {static_cast<int>(info.width), static_cast<int>(info.height), info.k[0], info.k[4], info.k[2],
                  info.k[5], 0.001};
  const std::size_t w = info.width;
  f.rgb.resize(3 * w * info.height);
  f.depth.resize(w * info.height);
  for (std::uint32_t y = 0; y < info.height; ++y) {
    const auto colour = imageRow(rgb, y, 3 * w);
    std::uint8_t* out = f.rgb.data() + 3 * w * y;
    std::copy(colour.begin(), colour.end(), out);
    if (bgr)
      for (std::size_t x = 0; x < w; ++x) std::swap(out[3 * x], out[3 * x + 2]);
    const auto range = imageRow(depth, y, (metres ? 4 : 2) * w);
    for (std::size_t x = 0; x < w; ++x) {
      if (metres) {
        float z_m;
        std::memcpy(&z_m, range.data() + 4 * x, 4);
        f.depth[w * y + x] =
            std::isfinite(z_m) && z_m > 0 ? static_cast<std::uint16_t>(std::min(65535.0f, std::round(z_m * 1000))) : 0;
      } else {
        std::memcpy(&f.depth[w * y + x], range.data() + 2 * x, 2);
      }
    }
  }
  return f;
}

LidarScan toLidarScan(const LaserScanMsg& s) {
  LidarScan scan;
  scan.stamp = s.header.stamp;
  scan.points.reserve(s.ranges.size());
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    const double range = s.ranges[i];
    if (!std::isfinite(range) || range <= 0.0 || range < s.range_min || range > s.range_max) continue;
    const double angle = double{s.angle_min} + static_cast<double>(i) * double{s.angle_increment};
    LidarPoint p;
    p.x = static_cast<float>(range * std::cos(angle));
    p.y = static_cast<float>(range * std::sin(angle));
    p.intensity = i < s.intensities.size() ? s.intensities[i] : 0.f;
    p.time_offset_s = static_cast<float>(static_cast<double>(i) * double{s.time_increment});
    scan.points.push_back(p);
  }
  return scan;
}

}  // namespace tslam::hal::ros2
