#include "tslam/hal/devices/usb_guard.hpp"

#include <charconv>

namespace tslam::hal::devices {

namespace {

std::optional<std::uint16_t> hex16(std::string_view text) {
  std::uint16_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (error != std::errc() || end != text.data() + text.size() || text.size() != 4) return std::nullopt;
  return value;
}

}  // namespace

UsbDeviceId parseUsbId(const std::string& name, const std::string& text, const std::string& what) {
  const auto colon = text.find(':');
  const auto vendor = colon == std::string::npos ? std::nullopt : hex16(std::string_view(text).substr(0, colon));
  const auto product = colon == std::string::npos ? std::nullopt : hex16(std::string_view(text).substr(colon + 1));
  if (!vendor || !product)
    throw DeviceError(what + ": '" + text + "' is not a USB vendor:product id such as 2639:0300 (lsusb shows it)");
  return {name, *vendor, *product};
}

UsbGuardedStream::UsbGuardedStream(std::unique_ptr<DeviceStream> device, std::shared_ptr<UsbEnumerator> bus,
                                   UsbDeviceId id, Duration poll_interval)
    : device_(std::move(device)),
      bus_(std::move(bus)),
      monitor_(*bus_, {std::move(id)}),
      poll_interval_(poll_interval) {}

void UsbGuardedStream::poll() {
  const auto now = std::chrono::steady_clock::now();
  if (last_poll_ && now - *last_poll_ < poll_interval_) return;
  last_poll_ = now;
  monitor_.poll(SensorClock::now());
  const StreamHealth usb = monitor_.health().front();
  const bool present = usb.health.state == HealthState::ok;
  const std::lock_guard lock(mutex_);
  if (present_ && !present) device_->close();  // unplugged: its port is gone with it
  if (!present_ && present) reopen_ = true;
  present_ = present;
  reason_ = present ? std::string() : usb.health.reason;
}

void UsbGuardedStream::open() {
  last_poll_.reset();
  poll();
  if (!present_) throw DeviceError(stream() + ": " + reason_);
  reopen_ = false;
  device_->open();
}

ReadResult<SensorMessage> UsbGuardedStream::read(Duration timeout) {
  poll();
  if (!present_) return {ReadStatus::disconnected, std::nullopt, reason_};  // the merge waits before the next try
  if (reopen_) {
    try {
      device_->open();
      reopen_ = false;
    } catch (const DeviceError& e) {
      return {ReadStatus::disconnected, std::nullopt, e.what()};  // enumerated, its port not there yet: retried
    }
  }
  return device_->read(timeout);
}

Health UsbGuardedStream::health() const {
  Health h = device_->health();
  const std::lock_guard lock(mutex_);
  if (!present_ && !reason_.empty()) {
    h.state = HealthState::disconnected;
    h.reason = reason_;
  }
  return h;
}

}  // namespace tslam::hal::devices
