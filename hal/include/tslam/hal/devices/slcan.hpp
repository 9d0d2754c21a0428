#pragma once
// Serial-line CAN ("slcan", the Lawicel ASCII protocol of common USB-CAN
// adapters). Each message ends in '\r':
//   tIIILDD..   standard frame: 3 hex id digits, DLC digit, 2 hex per byte
//   TIIIIIIIILDD.. extended frame: 8 hex id digits
//   rIIIL / RIIIIIIIIL remote request frames (no data)
//   optional 4 hex digits after the data: the adapter's ms timestamp
// Commands: S0..S8 bit rate (10k..1M), O open, C close; the adapter answers
// '\r' (ok) or '\a' (error).
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "tslam/hal/codec/decode_result.hpp"
#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/devices/can_bus.hpp"
#include "tslam/hal/devices/serial_port.hpp"

namespace tslam::hal::devices::slcan {

struct SlcanFrame {
  codec::CanFrame frame;
  bool extended_id = false;
  bool remote_request = false;
};

std::string encodeFrame(const SlcanFrame& frame);
// One line without its '\r'. Fails naming what is wrong.
codec::Decoded<SlcanFrame> decodeFrame(std::string_view line);
// The S command for a bit rate (10000 .. 1000000, the nine slcan rates).
std::optional<std::string> bitrateCommand(int bitrate);

// Splits the adapter's byte stream into lines and acknowledgements.
class LineSplitter {
 public:
  struct Item {
    enum class Kind { line, ack, error } kind = Kind::line;
    std::string line;  // for Kind::line
  };
  void feed(std::span<const std::uint8_t> bytes);
  std::optional<Item> next();
  std::uint64_t overlongLines() const noexcept { return overlong_; }

 private:
  std::string pending_;
  std::string buffer_;
  std::uint64_t overlong_ = 0;
};

struct SlcanConfig {
  std::string port = "/dev/ttyACM0";  // the adapter's tty
  int baud = 115200;                  // serial line rate (ignored by USB CDC adapters)
  int bitrate = 500000;               // CAN bit rate
  Duration command_timeout = std::chrono::milliseconds(500);
};

// CanBus over a serial-line adapter: open() sends C, S<n>, O and checks the
// acknowledgements; close() sends C.
class SlcanBus final : public CanBus {
 public:
  explicit SlcanBus(SlcanConfig config);
  std::string name() const override { return "slcan:" + config_.port; }
  void open() override;
  CanRead read(Duration timeout) override;
  void close() override;
  std::uint64_t garbage() const noexcept override { return malformed_ + splitter_.overlongLines(); }
  const std::string& lastError() const noexcept { return last_error_; }

 private:
  void command(const std::string& text, bool must_ack);

  SlcanConfig config_;
  SerialPort port_;
  LineSplitter splitter_;
  std::uint64_t malformed_ = 0;
  std::string last_error_;
};

}  // namespace tslam::hal::devices::slcan
