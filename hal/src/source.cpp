#include "tslam/hal/source.hpp"

namespace tslam::hal {

Time stampOf(const SensorMessage& message) noexcept {
  return std::visit([](const auto& m) { return m.stamp; }, message);
}

namespace {
struct NameOf {
  const char* operator()(const EncoderTicks&) const { return "encoders"; }
  const char* operator()(const ImuSample&) const { return "imu"; }
  const char* operator()(const LidarScan&) const { return "lidar"; }
  const char* operator()(const LidarPacket&) const { return "lidar_packets"; }
  const char* operator()(const RgbdFrame&) const { return "camera"; }
  const char* operator()(const RadiationReading&) const { return "radiation"; }
  const char* operator()(const GpioEdgeEvent&) const { return "gpio"; }
  const char* operator()(const LandmarkEvent&) const { return "landmarks"; }
  const char* operator()(const OdometryPose&) const { return "odometry"; }
};
}  // namespace

const char* streamName(const SensorMessage& message) noexcept { return std::visit(NameOf{}, message); }

}  // namespace tslam::hal
