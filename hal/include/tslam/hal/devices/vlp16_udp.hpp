#pragma once
// Velodyne VLP-16 over UDP: data packets (codec/vlp16.hpp, 1206 bytes) on
// port 2368 assembled into full rotations with per-point times. Packets are
// put back in order by their device timestamp (a small reorder window),
// duplicates dropped, gaps counted as lost packets, anything that is not a
// valid single-return VLP-16 packet counted as garbage; dual-return packets
// are counted and flagged in the health reason (not decoded).
// Times: the packet's timestamp (microseconds past the hour, the sensor's
// clock) is unwrapped across hours and mapped to SensorClock by the offset
// seen on the first packet; a jump of more than a second re-anchors it.
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/device.hpp"
#include "tslam/hal/devices/unique_fd.hpp"

namespace tslam::hal::devices {

struct Vlp16UdpConfig {
  std::string bind_address = "0.0.0.0";  // the interface the sensor sends to
  int port = 2368;                       // the sensor's data port (0: any free port, for tests)
  double cut_azimuth_deg = 0.0;          // where a rotation starts
  int reorder_window_packets = 8;        // packets held back to undo reordering (~10 ms)
  Duration stale_timeout = std::chrono::milliseconds(300);
  int receive_buffer_bytes = 4 << 20;  // SO_RCVBUF request (the kernel caps it at rmem_max)
};

struct Vlp16UdpStats {
  std::uint64_t datagrams = 0;
  std::uint64_t packets = 0;      // valid data packets used
  std::uint64_t garbage = 0;      // wrong size or undecodable
  std::uint64_t dual_return = 0;  // dual-return packets (not supported)
  std::uint64_t duplicates = 0;
  std::uint64_t late = 0;  // arrived after its place in the stream was passed
  std::uint64_t lost = 0;  // missing packets inferred from timestamp gaps
  std::uint64_t scans = 0;
};

class Vlp16UdpLidar final : public Lidar {
 public:
  explicit Vlp16UdpLidar(Vlp16UdpConfig config);
  std::string name() const override { return "vlp16:" + config_.bind_address + ":" + std::to_string(config_.port); }
  void open() override;
  ReadResult<LidarScan> read(Duration timeout) override;
  Health health() const override;
  void close() override { socket_.reset(); }
  // The UDP port actually bound (differs from the configured one when that is 0).
  int boundPort() const noexcept { return bound_port_; }
  const Vlp16UdpStats& stats() const noexcept { return stats_; }

 private:
  void receive(const std::vector<std::uint8_t>& bytes, Time arrival);
  std::optional<LidarScan> release(bool all);
  std::int64_t unwrapDeviceTime(std::uint32_t timestamp_us);

  Vlp16UdpConfig config_;
  UniqueFd socket_;
  int bound_port_ = 0;
  codec::vlp16::ScanAssembler assembler_;
  std::map<std::int64_t, std::vector<std::uint8_t>> reorder_;  // by device time, us
  std::deque<std::int64_t> recent_released_;
  std::optional<std::int64_t> last_released_us_;
  std::optional<std::uint32_t> last_timestamp_us_;
  std::int64_t hours_us_ = 0;
  std::optional<std::int64_t> offset_ns_;  // SensorClock - device time
  std::optional<Time> last_packet_arrival_;
  std::optional<Time> last_scan_;
  std::string last_garbage_;
  Vlp16UdpStats stats_;
};

}  // namespace tslam::hal::devices
