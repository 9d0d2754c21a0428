#pragma once
// Wheel encoders on CAN: every drive (CANopen node) sends its TPDO1
// (codec/wheel_can.hpp) once per cycle; one EncoderTicks is delivered per
// complete cycle, i.e. when every configured node has reported within one
// cycle window. Counter wrap-around is unwrapped per node; a frame equal to
// the node's previous one within the window is a duplicate and dropped; a
// cycle some node missed is dropped (positions are cumulative, so only a
// sample is lost); a node silent longer than the stale timeout makes the
// device stale, naming the node.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/device.hpp"
#include "tslam/hal/devices/can_bus.hpp"

namespace tslam::hal::devices {

struct CanEncoderConfig {
  std::vector<int> node_ids{1, 2, 3, 4};  // wheel i is node_ids[i] (FL, FR, RL, RR for mecanum)
  // The frames of one cycle arrive within this; must be well under the drives' cycle period.
  Duration cycle_window = std::chrono::milliseconds(5);
  Duration stale_timeout = std::chrono::milliseconds(200);       // a node silent this long: stale
  Duration reconnect_interval = std::chrono::milliseconds(500);  // between attempts to reopen a lost bus
};

struct CanEncoderStats {
  std::uint64_t frames = 0;          // TPDO1 frames of configured nodes
  std::uint64_t duplicates = 0;      // identical frame again within the cycle window
  std::uint64_t missed_cycles = 0;   // cycles dropped because some node did not report
  std::uint64_t foreign_frames = 0;  // other ids (not counted as garbage: the bus is shared)
  std::uint64_t malformed = 0;       // a configured node's id with a bad DLC, or an RTR
  std::uint64_t reconnects = 0;
};

// The cycle logic without any I/O (fed frames, returns samples).
class WheelCycleAssembler {
 public:
  WheelCycleAssembler(std::vector<int> node_ids, Duration cycle_window);
  std::optional<EncoderTicks> add(const codec::CanFrame& frame, bool remote_request, Time stamp);
  const CanEncoderStats& stats() const noexcept { return stats_; }
  // Last time each wheel's node was heard (nullopt: never).
  std::optional<Time> lastHeard(std::size_t wheel) const { return last_heard_.at(wheel); }
  std::size_t wheels() const noexcept { return node_ids_.size(); }
  int nodeId(std::size_t wheel) const { return node_ids_.at(wheel); }

 private:
  std::optional<std::size_t> wheelOf(std::uint32_t can_id) const;
  bool isDuplicate(std::size_t wheel, const codec::CanFrame& frame, Time stamp) const;
  void restartCycle();

  std::vector<int> node_ids_;
  Duration cycle_window_;
  std::optional<Time> cycle_start_;
  std::vector<codec::CanFrame> last_frame_;
  std::vector<codec::TickUnwrapper> unwrap_;
  std::vector<std::optional<codec::CanFrame>> in_cycle_;  // frame per wheel in the open cycle
  std::vector<std::int64_t> position_;
  std::vector<std::optional<Time>> last_heard_;
  CanEncoderStats stats_;
};

class CanEncoderDevice final : public EncoderDevice {
 public:
  CanEncoderDevice(std::unique_ptr<CanBus> bus, CanEncoderConfig config);
  std::string name() const override { return "encoders(" + bus_->name() + ")"; }
  void open() override;
  ReadResult<EncoderTicks> read(Duration timeout) override;
  Health health() const override;
  void close() override;
  CanEncoderStats stats() const;

 private:
  bool reopen(std::string& reason);
  std::optional<std::string> staleReason(Time now) const;

  std::unique_ptr<CanBus> bus_;
  CanEncoderConfig config_;
  WheelCycleAssembler assembler_;
  bool connected_ = false;
  Time opened_at_{};
  std::optional<Time> last_attempt_;
  std::string disconnect_reason_ = "not opened";
  std::optional<Time> last_data_;
  std::uint64_t messages_ = 0;
  std::uint64_t reconnects_ = 0;
};

}  // namespace tslam::hal::devices
