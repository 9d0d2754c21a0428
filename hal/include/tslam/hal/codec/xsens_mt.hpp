#pragma once
// Xsens MT low-level communication protocol (Xbus), as in the MT Low-Level
// Communication Protocol document: a message is
//   0xFA (preamble) 0xFF (bus id) MID LEN [EXTLEN_H EXTLEN_L if LEN = 0xFF] DATA CHECKSUM
// where the checksum makes the byte sum from bus id to checksum 0 mod 256.
// MTData2 (MID 0x36) data is a list of packets: XDI (uint16 BE), size
// (uint8), payload (big-endian). Used here: PacketCounter 0x1020 (uint16),
// SampleTimeFine 0x1060 (uint32, 10 kHz ticks), Acceleration 0x4020 and
// RateOfTurn 0x8020 (3 x float32, m/s^2 and rad/s). Unknown XDIs are skipped.
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <vector>

#include "tslam/hal/codec/decode_result.hpp"

namespace tslam::hal::codec::xsens {

constexpr std::uint8_t kPreamble = 0xFA;
constexpr std::uint8_t kBusId = 0xFF;
constexpr std::uint8_t kMidMtData2 = 0x36;
constexpr std::uint16_t kXdiPacketCounter = 0x1020;
constexpr std::uint16_t kXdiSampleTimeFine = 0x1060;
constexpr std::uint16_t kXdiAcceleration = 0x4020;
constexpr std::uint16_t kXdiRateOfTurn = 0x8020;
constexpr double kSampleTimeFineHz = 10000.0;

struct XbusMessage {
  std::uint8_t mid = 0;
  std::vector<std::uint8_t> data;
};

std::vector<std::uint8_t> encodeMessage(const XbusMessage& message);

// One inertial sample as MTData2 carries it.
struct MtData2Sample {
  std::optional<std::uint16_t> packet_counter;
  std::optional<std::uint32_t> sample_time_fine;
  std::optional<Eigen::Vector3f> acceleration_m_s2;
  std::optional<Eigen::Vector3f> rate_of_turn_rad_s;
};

XbusMessage encodeMtData2(const MtData2Sample& sample);
// Fails on a wrong MID, a truncated packet, or a known XDI of the wrong size.
Decoded<MtData2Sample> decodeMtData2(const XbusMessage& message);

// Splits a serial byte stream into Xbus messages. Garbage and corrupt
// messages (bad checksum, impossible length) are skipped by resynchronising
// on the next preamble; they are counted, never returned.
class XbusFramer {
 public:
  void feed(std::span<const std::uint8_t> bytes);
  std::optional<XbusMessage> next();
  std::uint64_t skippedBytes() const noexcept { return skipped_bytes_; }
  std::uint64_t checksumErrors() const noexcept { return checksum_errors_; }

 private:
  std::deque<std::uint8_t> buffer_;
  std::uint64_t skipped_bytes_ = 0;
  std::uint64_t checksum_errors_ = 0;
};

}  // namespace tslam::hal::codec::xsens
