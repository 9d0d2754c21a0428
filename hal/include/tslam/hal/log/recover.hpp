#pragma once
// Rebuilds a complete log from a damaged one: a file cut short (power cut,
// killed recorder) or with corrupt bytes. Reads the data section record by
// record, keeps every chunk whose CRC holds, reports every corrupt chunk
// with its byte offset, resynchronises on the next valid chunk after
// garbage, and writes a new file with a fresh summary.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/log/mcap_writer.hpp"

namespace tslam::hal::log {

struct CorruptRegion {
  std::uint64_t offset = 0;  // of the record (or garbage) in the input
  std::uint64_t length = 0;  // bytes skipped
  std::string reason;
};

struct RecoveryReport {
  std::uint64_t input_bytes = 0;
  std::uint64_t chunks = 0;           // recovered
  std::uint64_t messages = 0;         // recovered
  std::uint64_t orphan_messages = 0;  // lost: their channel record was in a corrupt region
  std::vector<CorruptRegion> corrupt;
  std::optional<std::uint64_t> truncated_at;  // offset of the first incomplete record
  bool had_data_end = false;                  // the input's data section was complete
};

// Throws LogError if `in` cannot be read or is not an MCAP file at all.
RecoveryReport recoverLog(const std::filesystem::path& in, const std::filesystem::path& out,
                          McapWriterOptions options = {});

}  // namespace tslam::hal::log
