// libFuzzer: the field log's message codecs. The first byte picks the sensor
// kind, the rest is its payload; decoding may only refuse with LogError, and
// what decodes re-encodes without throwing.
#include <cstddef>
#include <cstdint>
#include <span>

#include "tslam/hal/log/message_codec.hpp"

namespace lg = tslam::hal::log;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t kind = data[0] % lg::kSensorKinds;
  try {
    const tslam::hal::SensorMessage message =
        lg::decodeMessage(kind, std::span(data + 1, size - 1), tslam::hal::Time{}, "fuzz");
    lg::encodeMessage(message);
  } catch (const lg::LogError&) {
  }
  return 0;
}
