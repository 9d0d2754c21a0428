#pragma once
// The life cycle every device backend follows: open -> read (with timeout)
// ... -> close, with a health report at any time. One interface per message
// type; a backend is a concrete class chosen by name in configuration.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "tslam/hal/messages.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::hal {

enum class HealthState : std::uint8_t { ok, stale, disconnected };
const char* toString(HealthState state) noexcept;

struct Health {
  HealthState state = HealthState::disconnected;
  std::string reason;  // empty when ok
  std::optional<Time> last_data;
  std::uint64_t messages = 0;  // delivered since open
  std::uint64_t garbage = 0;   // undecodable inputs seen and discarded
};

enum class ReadStatus : std::uint8_t {
  message,       // a message was delivered
  timeout,       // nothing arrived within the timeout
  disconnected,  // the device went away; read again to retry
  end_of_stream  // a finite source (replay, script) is exhausted
};

template <class Message>
struct ReadResult {
  ReadStatus status = ReadStatus::timeout;
  std::optional<Message> message;
  std::string reason;  // why, when status is not `message`
};

// Thrown by open() when a device cannot be opened at all; the message names
// the device and the cause.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class Message>
class Device {
 public:
  using message_type = Message;
  virtual ~Device() = default;
  virtual std::string name() const = 0;
  virtual void open() = 0;
  virtual ReadResult<Message> read(Duration timeout) = 0;
  virtual Health health() const = 0;
  virtual void close() = 0;
};

using EncoderDevice = Device<EncoderTicks>;
using ImuDevice = Device<ImuSample>;
using RgbdCamera = Device<RgbdFrame>;
using Lidar = Device<LidarScan>;
using GpioInput = Device<GpioEdgeEvent>;
using RadiationProbe = Device<RadiationReading>;
using LandmarkSource = Device<LandmarkEvent>;

// Reads until end of stream or until `on_message` returns false; `on_other`
// sees every non-message result. Returns the number of messages delivered.
template <class Message, class OnMessage, class OnOther>
std::uint64_t pump(Device<Message>& device, Duration timeout, OnMessage&& on_message, OnOther&& on_other) {
  std::uint64_t delivered = 0;
  for (;;) {
    ReadResult<Message> result = device.read(timeout);
    if (result.status == ReadStatus::message) {
      ++delivered;
      if (!on_message(*result.message)) return delivered;
      continue;
    }
    on_other(result);
    if (result.status == ReadStatus::end_of_stream) return delivered;
  }
}

}  // namespace tslam::hal
