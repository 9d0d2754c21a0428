// libFuzzer: the MCAP reader (summary, chunk and message indexes, every chunk,
// the message cursor, `log info`) on arbitrary bytes. It may only refuse with
// LogError.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "tslam/hal/log/log_info.hpp"
#include "tslam/hal/log/mcap_reader.hpp"

namespace lg = tslam::hal::log;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = tslam::fuzz::writeScratch("reader.mcap", data, size);
  try {
    const lg::McapReader reader(path);
    for (const lg::ChunkIndex& chunk : reader.chunkIndexes()) {
      try {
        reader.readChunk(chunk);
        reader.readMessageIndexes(chunk);
      } catch (const lg::LogError&) {
      }
    }
    try {
      lg::MessageCursor cursor(reader);
      while (cursor.next()) {
      }
    } catch (const lg::LogError&) {
    }
    lg::describeLog(reader, {});
  } catch (const lg::LogError&) {
  }
  return 0;
}
