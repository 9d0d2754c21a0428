#pragma once
// Reads a complete MCAP file through its summary: schemas, channels,
// statistics, chunk indexes, metadata; chunks are decompressed and CRC-checked
// on demand. A file without a valid summary (a recording cut short) is
// refused with a message pointing at `tunnelslam log recover`.
#include <filesystem>
#include <memory>
#include <optional>
#include <queue>
#include <set>
#include <span>
#include <string_view>
#include <vector>

#include "tslam/hal/log/mcap_types.hpp"

namespace tslam::hal::log {

// A read-only memory map of a whole file.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path);  // throws LogError
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::span<const std::uint8_t> bytes() const noexcept { return {data_, size_}; }

 private:
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

class McapReader {
 public:
  explicit McapReader(const std::filesystem::path& path);  // throws LogError
  const std::filesystem::path& path() const noexcept { return path_; }
  std::uint64_t fileSize() const noexcept { return file_->bytes().size(); }
  const std::string& profile() const noexcept { return profile_; }
  const std::string& library() const noexcept { return library_; }
  const std::map<std::uint16_t, Schema>& schemas() const noexcept { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const noexcept { return channels_; }
  const Statistics& statistics() const noexcept { return statistics_; }
  const std::vector<ChunkIndex>& chunkIndexes() const noexcept { return chunk_indexes_; }
  const std::vector<Metadata>& metadata() const noexcept { return metadata_; }
  const Channel* channelByTopic(std::string_view topic) const noexcept;
  // The messages of one chunk in file order; throws LogError (naming the
  // chunk's offset) if it is corrupt.
  std::vector<Message> readChunk(const ChunkIndex& chunk) const;
  // Per channel, (log_time, offset in the chunk's uncompressed records) of
  // each of a chunk's messages, from its Message Index records: no
  // decompression. Empty if the chunk has none; throws LogError if they are
  // malformed.
  using MessageIndexes = std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>;
  MessageIndexes readMessageIndexes(const ChunkIndex& chunk) const;

 private:
  void readSummary(std::uint64_t summary_start, std::uint64_t summary_end);

  std::filesystem::path path_;
  std::shared_ptr<MappedFile> file_;
  std::string profile_, library_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  Statistics statistics_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<Metadata> metadata_;
};

// A log's messages in log_time order (ties in file order), reading one chunk
// at a time, so memory stays at a few chunks whatever the log's length.
class MessageCursor {
 public:
  // `channel_ids` empty: every channel.
  explicit MessageCursor(const McapReader& reader, std::set<std::uint16_t> channel_ids = {});
  std::optional<Message> next();

 private:
  struct Pending {
    std::uint64_t log_time;
    std::uint64_t order;  // file order, for ties
    std::shared_ptr<Message> message;
    bool operator>(const Pending& o) const noexcept {
      return log_time != o.log_time ? log_time > o.log_time : order > o.order;
    }
  };
  void loadChunk();

  const McapReader& reader_;
  std::set<std::uint16_t> channel_ids_;
  std::vector<ChunkIndex> chunks_;  // by message_start_time, then offset
  std::size_t next_chunk_ = 0;
  std::uint64_t order_ = 0;
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> pending_;
};

}  // namespace tslam::hal::log
