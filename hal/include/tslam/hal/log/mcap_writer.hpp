#pragma once
// Writes an MCAP file: schemas and channels in the data section as they are
// added, messages in compressed chunks (each followed by its message
// indexes), and on close the Data End record, the summary (schemas,
// channels, chunk indexes, statistics, metadata indexes), summary offsets
// and the footer, with the CRCs the spec defines.
//
// Crash safety: everything up to the last flush() is in the OS (survives a
// killed process); up to the last sync() it is on the disk (survives a power
// cut). A file cut anywhere is readable up to its last complete chunk by
// recoverLog() (recover.hpp).
#include <filesystem>
#include <map>
#include <vector>

#include "tslam/hal/log/mcap_types.hpp"

namespace tslam::hal::log {

struct McapWriterOptions {
  Compression compression = Compression::zstd;
  // A chunk is closed once its uncompressed records reach this size (and on
  // every flush()). Bigger compresses better; smaller loses less in a crash.
  std::size_t chunk_size_bytes = 1u << 20;
  int zstd_level = 1;  // zstd's fastest standard level: the robot's CPU goes to SLAM
  std::string profile = "x-tslam";
  std::string library = "tunnelslam";
};

class McapWriter {
 public:
  // Creates (truncates) the file and writes magic and header; throws LogError.
  McapWriter(std::filesystem::path path, McapWriterOptions options = {});
  ~McapWriter();  // close()s, swallowing errors; call close() to see them
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids are assigned 1, 2, ... unless `schema.id` / `channel.id` is set
  // (recovery keeps the original ids). Return the id in use.
  std::uint16_t addSchema(Schema schema);
  std::uint16_t addChannel(Channel channel);
  void addMetadata(const Metadata& metadata);
  void write(const Message& message);

  void flush();  // close the open chunk, hand all bytes to the OS
  void sync();   // flush() and fdatasync()
  void close();  // summary, footer, fsync; the file is complete
  bool isOpen() const noexcept { return fd_ >= 0; }

  const std::filesystem::path& path() const noexcept { return path_; }
  // Bytes in the file once flushed (written plus buffered plus the open chunk, uncompressed).
  std::uint64_t sizeEstimate() const noexcept { return file_offset_ + out_.size() + chunk_.size(); }
  const Statistics& statistics() const noexcept { return stats_; }
  // Messages of `channel_id` in chunks wholly handed to the OS: after a write
  // error (disk full, file too large) what the file really holds.
  std::uint64_t messagesOnDisk(std::uint16_t channel_id) const noexcept {
    const auto it = on_disk_.find(channel_id);
    return it == on_disk_.end() ? 0 : it->second;
  }

 private:
  void closeChunk();
  void drain();
  void writeSummaryAndFooter();

  std::filesystem::path path_;
  McapWriterOptions options_;
  int fd_ = -1;
  std::vector<std::uint8_t> out_;  // bytes not yet handed to the OS
  std::map<std::uint16_t, std::uint64_t> undrained_, on_disk_;  // messages per channel: in out_, in the file
  std::uint64_t file_offset_ = 0;  // bytes handed to the OS
  std::uint32_t data_crc_ = 0;     // over every byte written so far (magic included)

  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata_spans_;  // offset, length
  std::vector<std::string> metadata_names_;
  Statistics stats_;

  std::vector<std::uint8_t> chunk_;  // uncompressed records of the open chunk
  std::uint64_t chunk_start_time_ = 0, chunk_end_time_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>
      chunk_index_;  // channel -> (time, offset)
};

}  // namespace tslam::hal::log
