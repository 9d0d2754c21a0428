// libFuzzer: the cloud readers (PLY, PCD, KITTI .bin) on arbitrary bytes.
// Built three times, TSLAM_FUZZ_FORMAT choosing the reader. A reader may only
// refuse with CloudFileError; whatever it accepts is a consistent cloud.
#include <cstddef>
#include <cstdint>
#include <string>

#include "io_common.hpp"

namespace reg = tslam::registration;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const reg::CloudFile file = TSLAM_FUZZ_FORMAT("fuzz", bytes);
    file.cloud.checkConsistent();
    if (file.cloud.size() + file.dropped_non_finite != file.points_in_file) __builtin_trap();
  } catch (const reg::CloudFileError&) {
  }
  return 0;
}
