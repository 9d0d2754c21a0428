#pragma once
// The ROS 2 message types a bag is read for, decoded from their CDR bytes
// (cdr.hpp) by pure functions, and their conversion into hal messages.
// Field order and types are those of the ROS 2 interface definitions
// (common_interfaces: std_msgs, geometry_msgs, sensor_msgs, nav_msgs,
// tf2_msgs); a message of another layout fails with a CdrError naming the
// field where it stopped making sense.
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tslam/hal/messages.hpp"
#include "tslam/hal/ros2/cdr.hpp"

namespace tslam::hal::ros2 {

// std_msgs/msg/Header: builtin_interfaces/Time (int32 sec, uint32 nanosec) and frame_id.
struct Header {
  Time stamp{};
  std::string frame_id;
};

// sensor_msgs/msg/PointField datatype codes.
enum class PointFieldType : std::uint8_t {
  int8 = 1,
  uint8 = 2,
  int16 = 3,
  uint16 = 4,
  int32 = 5,
  uint32 = 6,
  float32 = 7,
  float64 = 8
};
std::size_t pointFieldSize(std::uint8_t datatype) noexcept;  // 0 for an unknown code

struct PointField {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 1;
};

struct PointCloud2 {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
};

struct LaserScanMsg {
  Header header;
  float angle_min = 0, angle_max = 0, angle_increment = 0;
  float time_increment = 0, scan_time = 0;
  float range_min = 0, range_max = 0;
  std::vector<float> ranges, intensities;
};

struct ImuMsg {
  Header header;
  ImuSample sample;  // stamp from the header
};

struct OdometryMsg {
  Header header;
  std::string child_frame_id;
  OdometryPose pose;  // stamp from the header; twist in the child frame, as ROS defines it
};

// geometry_msgs/msg/TransformStamped: T_parent_child maps child-frame
// coordinates into header.frame_id.
struct TransformStamped {
  Header header;
  std::string child_frame_id;
  Eigen::Isometry3d T_parent_child = Eigen::Isometry3d::Identity();
};

struct ImageMsg {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string encoding;  // rgb8, bgr8, 16UC1, 32FC1, ...
  bool is_bigendian = false;
  std::uint32_t step = 0;  // bytes per row
  std::vector<std::uint8_t> data;
};

struct CameraInfoMsg {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  double k[9] = {};  // row-major [fx 0 cx; 0 fy cy; 0 0 1]
};

PointCloud2 decodePointCloud2(std::span<const std::uint8_t> cdr);
LaserScanMsg decodeLaserScan(std::span<const std::uint8_t> cdr);
ImuMsg decodeImu(std::span<const std::uint8_t> cdr);
OdometryMsg decodeOdometry(std::span<const std::uint8_t> cdr);
std::vector<TransformStamped> decodeTfMessage(std::span<const std::uint8_t> cdr);
// realsense2_camera_msgs/msg/RGBD: colour, depth and the colour CameraInfo.
struct RgbdMsg {
  Header header;
  CameraInfoMsg rgb_info;
  ImageMsg rgb, depth;
};
RgbdMsg decodeRgbd(std::span<const std::uint8_t> cdr);
ImageMsg decodeImage(std::span<const std::uint8_t> cdr);
CameraInfoMsg decodeCameraInfo(std::span<const std::uint8_t> cdr);
// The encodings toRgbdFrame reads, by role.
bool isColourEncoding(const std::string& encoding) noexcept;
bool isDepthEncoding(const std::string& encoding) noexcept;

// An aligned colour + depth pair as an RgbdFrame stamped at the colour
// image's stamp: rgb8 or bgr8 colour, 16UC1 depth in millimetres or 32FC1 in
// metres (REP 118; stored as millimetres), intrinsics from the CameraInfo's
// K. Throws CdrError naming what does not fit (another encoding, sizes that
// differ, rows shorter than `step` says).
RgbdFrame toRgbdFrame(const CameraInfoMsg& info, const ImageMsg& rgb, const ImageMsg& depth);

// A cloud as a LidarScan in its own frame: x, y, z (float32 or float64, any
// offsets), intensity and ring when present (any numeric type), and the
// per-point time from a field named time, t or timestamp: float fields in
// seconds, integer fields in nanoseconds, relative to the header stamp, or
// absolute (a float above 1e5 s or an integer above 1e15 ns), which is made
// relative. When points are timed before the stamp (drivers that stamp the
// end of the sweep) the stamp moves to the first point, as LidarScan says.
// Points with a non-finite coordinate are dropped. Throws CdrError when the
// layout cannot be read (no x/y/z, a field outside point_step, data shorter
// than width * height * point_step).
struct CloudConversion {
  LidarScan scan;
  bool has_point_time = false;
  std::size_t dropped_points = 0;  // non-finite
};
CloudConversion toLidarScan(const PointCloud2& cloud);

// A planar scan as a LidarScan in the laser frame (z = 0): each range within
// [range_min, range_max] and above zero becomes a point at angle_min + i *
// angle_increment, timed i * time_increment after the stamp.
LidarScan toLidarScan(const LaserScanMsg& scan);

}  // namespace tslam::hal::ros2
