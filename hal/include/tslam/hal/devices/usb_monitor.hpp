#pragma once
// Presence of the robot's USB devices (RealSense camera, USB IMU, CAN
// adapter) by vendor/product id, so health can say "camera unplugged" and
// the pipeline carries on with the other sensors. Hot-plug is seen by
// re-enumerating the bus on every poll (a few times per second is cheap),
// which works whether or not libusb has hot-plug support on the platform.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/device.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::hal::devices {

struct UsbDeviceId {
  std::string name;  // "camera", "imu", "can"
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
};

struct UsbAttached {
  std::uint16_t vendor_id = 0, product_id = 0;
  std::uint8_t bus = 0, address = 0;
};

class UsbEnumerator {
 public:
  virtual ~UsbEnumerator() = default;
  // Every device on every bus now; throws DeviceError if the bus cannot be read.
  virtual std::vector<UsbAttached> list() = 0;
};

// libusb-1.0; throws DeviceError when libusb cannot start (or was not built in).
std::unique_ptr<UsbEnumerator> openLibusb();
bool haveLibusb() noexcept;

class UsbPresenceMonitor {
 public:
  UsbPresenceMonitor(UsbEnumerator& bus, std::vector<UsbDeviceId> wanted);
  struct Change {
    std::string name;
    bool present = false;
  };
  // Enumerates the bus; returns the devices that appeared or went away
  // since the previous poll (every wanted device on the first poll).
  std::vector<Change> poll(Time now);
  // One entry per wanted device: ok "bus 1 address 4", or disconnected "camera (8086:0b07) unplugged".
  std::vector<StreamHealth> health() const;

 private:
  struct State {
    UsbDeviceId id;
    std::optional<UsbAttached> where;
    std::optional<Time> seen;
    bool polled = false;
  };
  UsbEnumerator& bus_;
  std::vector<State> devices_;
  std::string bus_error_;
};

// "8086:0b07".
std::string usbIdText(std::uint16_t vendor_id, std::uint16_t product_id);

}  // namespace tslam::hal::devices
