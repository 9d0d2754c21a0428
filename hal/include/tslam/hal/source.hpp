#pragma once
// All of a robot's sensor streams merged into one, in time order: what the
// pipeline consumes. The simulator, a field-log replay and a set of live
// devices each implement it, so the pipeline cannot tell them apart.
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tslam/hal/device.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::hal {

using SensorMessage = std::variant<EncoderTicks, ImuSample, LidarScan, LidarPacket, RgbdFrame, RadiationReading,
                                   GpioEdgeEvent, LandmarkEvent, OdometryPose>;

Time stampOf(const SensorMessage& message) noexcept;

// Name of a stream as used in configuration, logs and health reports.
const char* streamName(const SensorMessage& message) noexcept;

struct StreamHealth {
  std::string stream;  // "encoders", "imu", "lidar", ...
  Health health;
};

class MessageSource {
 public:
  virtual ~MessageSource() = default;
  // The next message in stamp order; nullopt when the source is exhausted
  // (or stopped). Stamps never go backwards.
  virtual std::optional<SensorMessage> next() = 0;
  virtual std::vector<StreamHealth> health() const = 0;
};

}  // namespace tslam::hal
