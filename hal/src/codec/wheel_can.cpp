#include "tslam/hal/codec/wheel_can.hpp"

#include <stdexcept>
#include <string>

namespace tslam::hal::codec {

namespace {

constexpr std::uint32_t kMaxNodeId = 127;

void putI32(std::array<std::uint8_t, 8>& data, std::size_t at, std::int32_t value) {
  const auto u = static_cast<std::uint32_t>(value);
  for (std::size_t i = 0; i < 4; ++i) data[at + i] = static_cast<std::uint8_t>((u >> (8 * i)) & 0xFF);
}

std::int32_t getI32(const std::array<std::uint8_t, 8>& data, std::size_t at) {
  std::uint32_t u = 0;
  for (std::size_t i = 0; i < 4; ++i) u |= static_cast<std::uint32_t>(data[at + i]) << (8 * i);
  return static_cast<std::int32_t>(u);
}

std::string hex(std::uint32_t v) {
  static const char* digits = "0123456789ABCDEF";
  std::string s;
  do {
    s.insert(s.begin(), digits[v & 0xF]);
    v >>= 4;
  } while (v != 0);
  return "0x" + s;
}

}  // namespace

CanFrame encodeWheelPdo(const WheelPdo& pdo) {
  if (pdo.node_id == 0 || pdo.node_id > kMaxNodeId)
    throw std::invalid_argument("wheel PDO: node id " + std::to_string(pdo.node_id) + " outside 1..127");
  CanFrame frame;
  frame.id = kTpdo1Base + pdo.node_id;
  frame.dlc = 8;
  putI32(frame.data, 0, pdo.position_ticks);
  putI32(frame.data, 4, pdo.velocity_ticks_s);
  return frame;
}

Decoded<WheelPdo> decodeWheelPdo(const CanFrame& frame) {
  using R = Decoded<WheelPdo>;
  if (frame.id <= kTpdo1Base || frame.id > kTpdo1Base + kMaxNodeId)
    return R::failure("CAN id " + hex(frame.id) + " is not a TPDO1 (0x181..0x1FF)");
  if (frame.dlc != 8)
    return R::failure("CAN id " + hex(frame.id) + ": DLC " + std::to_string(frame.dlc) + ", expected 8");
  WheelPdo pdo;
  pdo.node_id = static_cast<std::uint8_t>(frame.id - kTpdo1Base);
  pdo.position_ticks = getI32(frame.data, 0);
  pdo.velocity_ticks_s = getI32(frame.data, 4);
  return R::success(pdo);
}

std::int64_t TickUnwrapper::update(std::int32_t position_ticks) noexcept {
  if (last_) {
    // Modular difference: wraps of the 32-bit counter vanish.
    const auto delta =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(position_ticks) - static_cast<std::uint32_t>(*last_));
    total_ += delta;
  } else {
    total_ = position_ticks;
  }
  last_ = position_ticks;
  return total_;
}

}  // namespace tslam::hal::codec
