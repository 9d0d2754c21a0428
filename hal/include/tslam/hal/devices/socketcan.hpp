#pragma once
// SocketCAN raw transport (Linux PF_CAN / CAN_RAW): one interface (can0,
// vcan0), kernel receive filters, kernel arrival timestamps (SO_TIMESTAMP,
// converted to the monotonic SensorClock). A kernel without CAN support
// makes open() throw a DeviceError that says so (EAFNOSUPPORT).
#include <string>
#include <vector>

#include "tslam/hal/devices/can_bus.hpp"
#include "tslam/hal/devices/unique_fd.hpp"

namespace tslam::hal::devices {

struct SocketCanConfig {
  std::string interface = "can0";
  std::vector<CanFilter> filters;  // empty: receive every frame
};

class SocketCanBus final : public CanBus {
 public:
  explicit SocketCanBus(SocketCanConfig config) : config_(std::move(config)) {}
  std::string name() const override { return "socketcan:" + config_.interface; }
  void open() override;
  CanRead read(Duration timeout) override;
  void close() override { fd_.reset(); }
  // Sends one frame (tests and tools; the encoder backend only listens).
  bool write(const codec::CanFrame& frame, bool extended_id, std::string& reason);

 private:
  SocketCanConfig config_;
  UniqueFd fd_;
};

}  // namespace tslam::hal::devices
