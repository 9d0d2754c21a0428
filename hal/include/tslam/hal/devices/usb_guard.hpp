#pragma once
// A device behind a USB link (a USB serial adapter, the camera): its
// presence on the bus decides its health and reconnection. Unplugged, the
// device is closed and reads as disconnected with the reason ("imu
// (2639:0300) unplugged"), whatever its port says; plugged back, it is
// reopened at once rather than at its port's next retry. The bus is polled
// through a UsbPresenceMonitor (libusb on the robot).
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "tslam/hal/devices/device_source.hpp"
#include "tslam/hal/devices/usb_monitor.hpp"

namespace tslam::hal::devices {

// One enumerator shared by the guarded streams' reader threads.
class SharedUsbBus final : public UsbEnumerator {
 public:
  explicit SharedUsbBus(std::unique_ptr<UsbEnumerator> bus) : bus_(std::move(bus)) {}
  std::vector<UsbAttached> list() override {
    const std::lock_guard lock(mutex_);
    return bus_->list();
  }

 private:
  std::mutex mutex_;
  std::unique_ptr<UsbEnumerator> bus_;
};

// "2639:0300" as a vendor and product id; throws DeviceError naming `what` otherwise.
UsbDeviceId parseUsbId(const std::string& name, const std::string& text, const std::string& what);

class UsbGuardedStream final : public DeviceStream {
 public:
  UsbGuardedStream(std::unique_ptr<DeviceStream> device, std::shared_ptr<UsbEnumerator> bus, UsbDeviceId id,
                   Duration poll_interval = std::chrono::milliseconds(250));
  const std::string& stream() const override { return device_->stream(); }
  // Throws DeviceError when the device is not on the bus.
  void open() override;
  ReadResult<SensorMessage> read(Duration timeout) override;
  Health health() const override;
  void close() override { device_->close(); }

 private:
  void poll();

  std::unique_ptr<DeviceStream> device_;
  std::shared_ptr<UsbEnumerator> bus_;
  UsbPresenceMonitor monitor_;
  Duration poll_interval_;
  std::optional<std::chrono::steady_clock::time_point> last_poll_;
  bool present_ = false;
  bool reopen_ = false;  // plugged back: open before the next read
  mutable std::mutex mutex_;
  std::string reason_;  // why it is disconnected, while absent
};

}  // namespace tslam::hal::devices
