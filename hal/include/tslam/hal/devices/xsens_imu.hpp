#pragma once
// Xsens MT IMU on a serial line: Xbus messages (codec/xsens_mt.hpp) split
// out of the byte stream, MTData2 samples (acceleration, rate of turn,
// SampleTimeFine, PacketCounter) delivered as ImuSample. Garbage and
// checksum failures are skipped by resynchronising (counted); counter gaps
// are counted as lost samples. A vanished line (unplugged, pty closed) reads
// as disconnected and is reopened, at the same path, on later reads.
// Times: SampleTimeFine (10 kHz, unwrapped at 32 bits) mapped to SensorClock
// by the offset seen on the first sample (re-anchored when the mapped time
// is more than a second off the arrival: a restarted sensor); samples
// without it are stamped on arrival. Stamps never go backwards.
#include <cstdint>
#include <optional>
#include <string>

#include "tslam/hal/codec/xsens_mt.hpp"
#include "tslam/hal/device.hpp"
#include "tslam/hal/devices/serial_port.hpp"

namespace tslam::hal::devices {

struct XsensImuConfig {
  std::string port = "/dev/ttyUSB0";  // or a stable /dev/serial/by-id/... name
  int baud = 115200;                  // the MTi's configured rate
  Duration stale_timeout = std::chrono::milliseconds(100);
  Duration reconnect_interval = std::chrono::milliseconds(500);
};

struct XsensImuStats {
  std::uint64_t samples = 0;
  std::uint64_t checksum_errors = 0;
  std::uint64_t skipped_bytes = 0;   // garbage between messages
  std::uint64_t decode_errors = 0;   // MTData2 that did not parse, or lacked acceleration / rate of turn
  std::uint64_t other_messages = 0;  // valid Xbus messages that are not MTData2 (acks, wake-up)
  std::uint64_t lost = 0;            // from PacketCounter gaps
  std::uint64_t out_of_order = 0;    // dropped: stamp not after the previous one
  std::uint64_t reconnects = 0;
};

class XsensImuDevice final : public ImuDevice {
 public:
  explicit XsensImuDevice(XsensImuConfig config) : config_(std::move(config)) {}
  std::string name() const override { return "xsens:" + config_.port; }
  void open() override;
  ReadResult<ImuSample> read(Duration timeout) override;
  Health health() const override;
  void close() override;
  XsensImuStats stats() const;

 private:
  bool reopen(std::string& reason);
  std::optional<ImuSample> nextSample(Time arrival);
  std::optional<ImuSample> toSample(const codec::xsens::MtData2Sample& data, Time arrival);

  XsensImuConfig config_;
  SerialPort port_;
  codec::xsens::XbusFramer framer_;
  std::uint64_t framer_checksum_base_ = 0, framer_skipped_base_ = 0;  // counts of earlier framers
  bool connected_ = false;
  std::string disconnect_reason_ = "not opened";
  std::optional<Time> last_attempt_;
  Time opened_at_{};
  std::optional<std::uint32_t> last_fine_;
  std::int64_t fine_wraps_ = 0;
  std::optional<std::int64_t> offset_ns_;
  std::optional<std::uint16_t> last_counter_;
  std::optional<Time> last_stamp_, last_arrival_;
  XsensImuStats stats_;
};

}  // namespace tslam::hal::devices
