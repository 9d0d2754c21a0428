#pragma once
// What a field log holds, per channel: message counts, rates, time span,
// data volume and gaps (stretches where a stream went quiet), read from the
// summary and the message indexes without decompressing a chunk. Behind
// `tunnelslam log info`.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/log/mcap_reader.hpp"

namespace tslam::hal::log {

struct TimeGap {
  std::uint64_t start_ns = 0;  // log_time of the last message before the gap
  double length_s = 0.0;
};

struct ChannelInfo {
  std::uint16_t id = 0;
  std::string topic;
  std::string message_encoding;
  std::string schema_name;
  std::uint64_t messages = 0;
  std::uint64_t first_ns = 0, last_ns = 0;
  double rate_hz = 0.0;            // (messages - 1) / span
  double median_interval_s = 0.0;  // between consecutive messages
  std::uint64_t record_bytes = 0;  // uncompressed Message records
  std::uint64_t gap_count = 0;     // intervals longer than gap_factor x median
  double longest_gap_s = 0.0;
  std::vector<TimeGap> gaps;             // the first max_gaps_listed of them
  std::optional<std::uint64_t> dropped;  // recorder drop count (tslam.recorder metadata), when present
};

struct LogInfo {
  std::string path;
  std::uint64_t file_bytes = 0;
  std::string profile, library;
  std::uint64_t messages = 0;
  std::uint32_t chunks = 0;
  std::string compression;               // of the chunks: "zstd", "lz4", "none", or "mixed"
  std::uint64_t uncompressed_bytes = 0;  // of all chunks
  std::uint64_t start_ns = 0, end_ns = 0;
  std::vector<ChannelInfo> channels;  // by channel id
  std::string stop_reason;            // why the recorder stopped early, if it did
};

struct LogInfoOptions {
  double gap_factor = 5.0;  // a gap: an interval longer than this many median intervals ...
  double min_gap_s = 0.0;   // ... and longer than this
  std::size_t max_gaps_listed = 10;
};

LogInfo describeLog(const McapReader& reader, const LogInfoOptions& options = {});

}  // namespace tslam::hal::log
