// libFuzzer: the ROS 2 CDR decoders a bag is read through (ros2_messages,
// ros2_write's VelodynePacket) and their conversions into hal messages. The
// first byte picks the message type, the rest is its CDR payload; kind 9
// feeds a sequence of colour, depth and CameraInfo messages (each a type byte,
// a 2-byte length and its CDR) to CameraPairing. Decoding may only refuse with
// CdrError, and what converts re-encodes without throwing.
#include <cstddef>
#include <cstdint>
#include <span>

#include "tslam/hal/ros2/camera_pairing.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"
#include "tslam/hal/ros2/ros2_write.hpp"

namespace ros2 = tslam::hal::ros2;

namespace {

using Bytes = std::span<const std::uint8_t>;

void reencode(const tslam::hal::RgbdFrame& frame) {
  if (frame.valid()) ros2::encodeRgbd(frame, "fuzz");
}

// Records of [type % 3][length, little-endian uint16][CDR]: colour, depth, info.
void pairing(Bytes bytes) {
  ros2::CameraPairing pairing;
  while (bytes.size() >= 3) {
    const int type = bytes[0] % 3;
    const std::size_t length = std::min<std::size_t>(bytes.size() - 3, bytes[1] | (bytes[2] << 8));
    const Bytes cdr = bytes.subspan(3, length);
    bytes = bytes.subspan(3 + length);
    try {
      std::optional<tslam::hal::RgbdFrame> frame;
      if (type == 0) frame = pairing.addColour(ros2::decodeImage(cdr));
      if (type == 1) frame = pairing.addDepth(ros2::decodeImage(cdr));
      if (type == 2) pairing.addInfo(ros2::decodeCameraInfo(cdr));
      if (frame) reencode(*frame);
    } catch (const ros2::CdrError&) {
    }
  }
}

void decodeOne(std::uint8_t kind, Bytes cdr) {
  switch (kind % 10) {
    case 0: {
      const auto conversion = ros2::toLidarScan(ros2::decodePointCloud2(cdr));
      ros2::encodePointCloud2(conversion.scan, "fuzz");
      break;
    }
    case 1: ros2::toLidarScan(ros2::decodeLaserScan(cdr)); break;
    case 2: ros2::decodeImu(cdr); break;
    case 3: ros2::decodeOdometry(cdr); break;
    case 4: ros2::decodeTfMessage(cdr); break;
    case 5: ros2::decodeImage(cdr); break;
    case 6: ros2::decodeCameraInfo(cdr); break;
    case 7: {
      const ros2::RgbdMsg rgbd = ros2::decodeRgbd(cdr);
      reencode(ros2::toRgbdFrame(rgbd.rgb_info, rgbd.rgb, rgbd.depth));
      break;
    }
    case 8: ros2::encodeVelodynePacket(ros2::decodeVelodynePacket(cdr)); break;
    default: pairing(cdr);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  try {
    decodeOne(data[0], Bytes(data + 1, size - 1));
  } catch (const ros2::CdrError&) {
  }
  return 0;
}
