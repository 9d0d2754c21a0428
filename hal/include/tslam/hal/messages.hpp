#pragma once
// Stamped sensor messages: what every device backend (real, sim, replay,
// mock) produces and what the estimation stage consumes. Units are SI unless
// the name says otherwise; frames are named in the field names.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tslam/hal/time.hpp"

namespace tslam::hal {

// Cumulative encoder counts of every wheel, sampled together. Counts are
// signed and unwrapped by the backend (a 32-bit drive counter wraps; this
// does not in a survey's lifetime).
struct EncoderTicks {
  static constexpr std::size_t kMaxWheels = 4;
  Time stamp{};
  std::uint8_t wheel_count = 0;
  std::array<std::int64_t, kMaxWheels> position_ticks{};
};

// One IMU sample in the IMU's own frame.
struct ImuSample {
  Time stamp{};
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear_acceleration_m_s2 = Eigen::Vector3d::Zero();  // specific force
};

// A wheel-odometry pose integrated by the robot's base controller (CARMEN
// ODOM, a ROS nav_msgs/Odometry): open chain, in the base's odometry frame.
// Velocities are in the robot frame; velocity_known is false when the source
// gives only poses.
struct OdometryPose {
  Time stamp{};
  Eigen::Isometry3d T_odom_robot = Eigen::Isometry3d::Identity();
  Eigen::Vector3d linear_velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();
  bool velocity_known = false;
};

// Pinhole intrinsics of a colour image with depth aligned to it.
struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  double depth_scale_m = 0.001;  // metres per depth unit (RealSense: 1 mm)
};

// Colour (RGB8, row-major) with aligned 16-bit depth (0 = no return).
struct RgbdFrame {
  Time stamp{};
  CameraIntrinsics intrinsics;
  std::vector<std::uint8_t> rgb;
  std::vector<std::uint16_t> depth;
  bool valid() const noexcept {
    const auto pixels = static_cast<std::size_t>(intrinsics.width) * static_cast<std::size_t>(intrinsics.height);
    return pixels > 0 && rgb.size() == 3 * pixels && depth.size() == pixels;
  }
};

// One decoded LIDAR return in the sensor frame.
struct LidarPoint {
  float x = 0.f, y = 0.f, z = 0.f;
  float intensity = 0.f;
  std::uint16_t ring = 0;
  float time_offset_s = 0.f;  // since LidarScan::stamp (start of the sweep)
};

// A full rotation. stamp is the time of the first point.
struct LidarScan {
  Time stamp{};
  std::vector<LidarPoint> points;
};

// A raw LIDAR datagram as it came off the wire (VLP-16: 1206 bytes).
struct LidarPacket {
  Time stamp{};
  std::vector<std::uint8_t> bytes;
};

enum class Edge : std::uint8_t { rising, falling };

// A GPIO input transition (radiation probe pulse, operator marker button).
struct GpioEdgeEvent {
  Time stamp{};
  std::uint32_t line = 0;
  Edge edge = Edge::rising;
};

// The robot's radiation probe: counts over an interval ending at stamp.
struct RadiationReading {
  Time stamp{};
  std::uint32_t counts = 0;
  double interval_s = 1.0;
  double dose_rate_uSv_h = 0.0;  // counts / interval_s * calibration factor
};

// A known landmark (section door, charging station) seen by some detector.
struct LandmarkEvent {
  Time stamp{};
  std::string landmark_id;
  Eigen::Isometry3d T_robot_landmark = Eigen::Isometry3d::Identity();
  double confidence = 0.0;  // 0..1
};

}  // namespace tslam::hal
