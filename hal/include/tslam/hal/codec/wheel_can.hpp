#pragma once
// Wheel-drive encoder frames on CAN, modelled on a CiA 402 drive's TPDO1:
//   COB-ID 0x180 + node id (node 1..127), DLC 8,
//   bytes 0..3: position actual value (object 0x6064), int32 little-endian, encoder ticks;
//   bytes 4..7: velocity actual value (object 0x606C), int32 little-endian, ticks per second.
// The drive's position counter wraps at 32 bits; TickUnwrapper makes it a
// continuous int64 count.
#include <array>
#include <cstdint>
#include <optional>

#include "tslam/hal/codec/decode_result.hpp"

namespace tslam::hal::codec {

// A classic CAN 2.0 frame (11-bit or 29-bit identifier, up to 8 data bytes).
struct CanFrame {
  std::uint32_t id = 0;
  std::uint8_t dlc = 0;
  std::array<std::uint8_t, 8> data{};
};

constexpr std::uint32_t kTpdo1Base = 0x180;

struct WheelPdo {
  std::uint8_t node_id = 0;  // 1..127
  std::int32_t position_ticks = 0;
  std::int32_t velocity_ticks_s = 0;
};

// Throws std::invalid_argument for a node id outside 1..127 (a programming error).
CanFrame encodeWheelPdo(const WheelPdo& pdo);
// Fails on an id that is not a TPDO1 (0x181..0x1FF) or a DLC other than 8.
Decoded<WheelPdo> decodeWheelPdo(const CanFrame& frame);

// Turns a wrapping 32-bit position into a continuous count (assumes fewer
// than 2^31 ticks between two samples).
class TickUnwrapper {
 public:
  std::int64_t update(std::int32_t position_ticks) noexcept;

 private:
  std::optional<std::int32_t> last_;
  std::int64_t total_ = 0;
};

}  // namespace tslam::hal::codec
