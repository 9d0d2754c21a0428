#pragma once
// A CAN interface as the encoder backend sees it: frames in, stamped on
// arrival. Two transports implement it: SocketCAN raw sockets (kernel
// timestamps) and a serial-line CAN adapter (ASCII slcan protocol).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::hal::devices {

struct CanRead {
  enum class Status { frame, timeout, disconnected } status = Status::timeout;
  codec::CanFrame frame;
  bool remote_request = false;  // RTR frame: no data
  bool extended_id = false;     // 29-bit identifier
  Time stamp{};                 // arrival (SensorClock)
  std::string reason;           // why, when disconnected
};

class CanBus {
 public:
  virtual ~CanBus() = default;
  virtual std::string name() const = 0;
  // Throws DeviceError naming the interface and the cause.
  virtual void open() = 0;
  virtual CanRead read(Duration timeout) = 0;
  virtual void close() = 0;
  // Undecodable input seen by the transport itself (garbled adapter lines).
  virtual std::uint64_t garbage() const noexcept { return 0; }
};

// Which identifiers to receive: (id & mask) == (accept & mask).
struct CanFilter {
  std::uint32_t accept = 0;
  std::uint32_t mask = 0;
};

}  // namespace tslam::hal::devices
