#pragma once
// The records of an MCAP file (https://mcap.dev/spec, major version 0) that
// the field log uses, as plain structs. Written and read by our own code.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace tslam::hal::log {

// Any problem reading or writing a log; the message names the file and, where
// it applies, the byte offset.
class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Opcode : std::uint8_t {
  header = 0x01,
  footer = 0x02,
  schema = 0x03,
  channel = 0x04,
  message = 0x05,
  chunk = 0x06,
  message_index = 0x07,
  chunk_index = 0x08,
  attachment = 0x09,
  attachment_index = 0x0A,
  statistics = 0x0B,
  metadata = 0x0C,
  metadata_index = 0x0D,
  summary_offset = 0x0E,
  data_end = 0x0F,
};

enum class Compression : std::uint8_t { none, zstd, lz4 };
// The spec's names: "" (none), "zstd", "lz4" (LZ4 frame format).
const char* compressionName(Compression compression) noexcept;
// Throws LogError for an unknown name.
Compression compressionFromName(const std::string& name);

struct Schema {
  std::uint16_t id = 0;  // never 0 in a file
  std::string name;
  std::string encoding;  // "jsonschema", or "x-tslam-layout" for our binary layouts
  std::string data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // "json", or "x-tslam-binary"
  std::map<std::string, std::string> metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;  // ns; tunnelslam writes the message stamp
  std::uint64_t publish_time = 0;
  std::vector<std::uint8_t> data;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  // including opcode and length prefix
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  Compression compression = Compression::none;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

}  // namespace tslam::hal::log
