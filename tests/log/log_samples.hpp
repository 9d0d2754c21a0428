#pragma once
// Sample messages of every sensor type with distinctive, exactly
// representable and awkward values (negative, NaN, extremes), and exact
// equality of messages through their log encoding.
#include <cmath>
#include <limits>
#include <vector>

#include "tslam/hal/log/message_codec.hpp"

namespace tslam::test {

using hal::SensorMessage;

inline hal::LidarPacket samplePacket(int i) {
  hal::LidarPacket p{hal::timeFromNanoseconds(1'000'000LL * i + 7), std::vector<std::uint8_t>(1206)};
  for (std::size_t k = 0; k < p.bytes.size(); ++k) p.bytes[k] = static_cast<std::uint8_t>((k * 31 + i) & 0xFF);
  return p;
}

inline hal::ImuSample sampleImu(int i) {
  return {hal::timeFromNanoseconds(5'000'000LL * i + 3), {0.001 * i, -0.25, 1e-300}, {0.1, -9.80665 + 1e-9 * i, 3.0}};
}

inline std::vector<SensorMessage> everyMessageType(int i) {
  using namespace tslam::hal;
  std::vector<SensorMessage> out;
  out.push_back(EncoderTicks{
      timeFromNanoseconds(10'000'000LL * i + 1), 4, {std::numeric_limits<std::int64_t>::min() + 1, -3, 1LL << 40, i}});
  ImuSample imu = sampleImu(i);
  imu.angular_velocity_rad_s.y() = std::numeric_limits<double>::quiet_NaN();
  out.push_back(imu);
  LidarScan scan{timeFromNanoseconds(100'000'000LL * i + 2), {}};
  for (int k = 0; k < 50; ++k)
    scan.points.push_back({0.5f * k, -1.25f, 3e-7f * k, 17.f, static_cast<std::uint16_t>(k % 16), 1e-5f * k});
  out.push_back(scan);
  out.push_back(samplePacket(i));
  RgbdFrame frame;
  frame.stamp = timeFromNanoseconds(33'333'333LL * i + 4);
  frame.intrinsics = {4, 3, 525.5, 524.25, 1.5, 1.25, 0.001};
  for (int k = 0; k < 36; ++k) frame.rgb.push_back(static_cast<std::uint8_t>(k * 7 + i));
  for (int k = 0; k < 12; ++k) frame.depth.push_back(static_cast<std::uint16_t>(65535 - k * 1000 - i));
  out.push_back(frame);
  out.push_back(RadiationReading{timeFromNanoseconds(1'000'000'000LL * i + 5), 123u + static_cast<unsigned>(i), 1.0,
                                 0.123456789012345678});
  out.push_back(GpioEdgeEvent{timeFromNanoseconds(777'000'000LL * i + 6), 17, i % 2 ? Edge::falling : Edge::rising});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(0.3 + i, Eigen::Vector3d(1, 2, 3).normalized()));
  T.translation() = Eigen::Vector3d(1234.5678, -0.1, 1.0 / 3.0);
  out.push_back(LandmarkEvent{timeFromNanoseconds(2'000'000'000LL * i + 8), "door-" + std::to_string(i), T, 0.875});
  OdometryPose odom;
  odom.stamp = timeFromNanoseconds(20'000'000LL * i + 9);
  odom.T_odom_robot = T.inverse();
  odom.linear_velocity_m_s = {1.5, 0.0, -0.0};
  odom.angular_velocity_rad_s = {0.0, 0.0, 0.01 * i};
  odom.velocity_known = i % 2 == 0;
  out.push_back(odom);
  return out;  // one per alternative of SensorMessage, in variant order
}

// Same type and the same log encoding: bit-exact equality (NaN equals NaN).
inline bool sameMessage(const SensorMessage& a, const SensorMessage& b) {
  return a.index() == b.index() && hal::stampOf(a) == hal::stampOf(b) &&
         hal::log::encodeMessage(a) == hal::log::encodeMessage(b);
}

}  // namespace tslam::test
