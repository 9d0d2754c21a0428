#pragma once
// A serial line (USB-serial adapter, UART, pseudo-terminal) in raw 8N1 mode:
// what the serial-line CAN adapter and the serial IMU talk through. Reads
// return whatever bytes arrived (partial messages included); a vanished
// device (unplugged adapter, closed pty master) reads as `disconnected`.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tslam/hal/devices/unique_fd.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::hal::devices {

struct SerialRead {
  enum class Status { data, timeout, disconnected } status = Status::timeout;
  std::vector<std::uint8_t> bytes;
  std::string reason;  // why, when disconnected
};

class SerialPort {
 public:
  // Opens and configures the line (raw, 8N1, no flow control, `baud`);
  // throws DeviceError naming the path and the cause. Standard rates only
  // (9600 .. 4000000).
  void open(const std::string& path, int baud);
  void close() noexcept { fd_.reset(); }
  bool isOpen() const noexcept { return fd_.valid(); }
  const std::string& path() const noexcept { return path_; }

  // Waits up to `timeout` for bytes and returns all that are available.
  SerialRead read(Duration timeout);
  // Writes every byte (waiting while the line is busy); false with `reason`
  // set if the line went away.
  bool write(std::span<const std::uint8_t> bytes, std::string& reason);
  bool write(const std::string& text, std::string& reason);

 private:
  UniqueFd fd_;
  std::string path_;
};

}  // namespace tslam::hal::devices
