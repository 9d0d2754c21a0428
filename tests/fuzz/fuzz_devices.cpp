// libFuzzer: the device decoders on arbitrary bytes, one target per device
// (TSLAM_FUZZ_DEVICE: 1 VLP-16 packets, 2 slcan lines and CAN wheel frames,
// 3 Xsens Xbus stream). Decoders return a failure, never throw.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/codec/xsens_mt.hpp"
#include "tslam/hal/devices/slcan.hpp"

namespace codec = tslam::hal::codec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
#if TSLAM_FUZZ_DEVICE == 1
  codec::vlp16::decodePacket(bytes);
  // The assembler across packets: the input cut into packet-sized pieces.
  codec::vlp16::ScanAssembler assembler;
  constexpr std::size_t kPacket = 1206;
  for (std::size_t at = 0; at < size; at += kPacket) {
    tslam::hal::LidarPacket packet;
    packet.bytes.assign(data + at, data + std::min(size, at + kPacket));
    assembler.add(packet);
  }
#elif TSLAM_FUZZ_DEVICE == 2
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find('\r', start), text.size());
    const auto frame = tslam::hal::devices::slcan::decodeFrame(text.substr(start, end - start));
    if (frame) codec::decodeWheelPdo(frame.value().frame);
    start = end + 1;
  }
#elif TSLAM_FUZZ_DEVICE == 3
  codec::xsens::XbusFramer framer;
  framer.feed(bytes);
  while (const auto message = framer.next()) codec::xsens::decodeMtData2(*message);
#else
#error "TSLAM_FUZZ_DEVICE: 1 vlp16, 2 slcan/CAN, 3 xsens"
#endif
  return 0;
}
