#include "tslam/hal/log/mcap_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "mcap_io.hpp"

namespace tslam::hal::log {

using detail::ByteReader;

MappedFile::MappedFile(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw LogError(path.string() + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    throw LogError(path.string() + ": cannot stat: " + std::strerror(errno));
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      throw LogError(path.string() + ": cannot map: " + std::strerror(errno));
    }
    data_ = static_cast<const std::uint8_t*>(p);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<std::uint8_t*>(data_), size_);
}

McapReader::McapReader(const std::filesystem::path& path) : path_(path), file_(std::make_shared<MappedFile>(path)) {
  const auto bytes = file_->bytes();
  const std::string name = path.string();
  constexpr std::size_t kMagic = sizeof(detail::kMagic);
  if (bytes.size() < kMagic || !std::equal(std::begin(detail::kMagic), std::end(detail::kMagic), bytes.begin()))
    throw LogError(name + ": not an MCAP file (bad magic at offset 0)");
  ByteReader head(bytes.subspan(kMagic), name + " (header)");
  if (head.get<std::uint8_t>() != static_cast<std::uint8_t>(Opcode::header))
    throw LogError(name + ": offset 8: the first record is not a Header");
  ByteReader header(head.bytes(head.get<std::uint64_t>()), name + " (header)");
  profile_ = header.string();
  library_ = header.string();

  const std::size_t tail = detail::kFooterRecordSize + kMagic;
  const bool ends_with_magic = bytes.size() >= kMagic + tail &&
                               std::equal(std::begin(detail::kMagic), std::end(detail::kMagic), bytes.end() - kMagic);
  if (!ends_with_magic || bytes[bytes.size() - tail] != static_cast<std::uint8_t>(Opcode::footer))
    throw LogError(name + ": no footer: the recording was cut short; run `tunnelslam log recover " + name +
                   " -o FIXED.mcap`");
  const std::size_t footer_at = bytes.size() - tail;
  ByteReader footer(bytes.subspan(footer_at + detail::kRecordPrefix, 20), name + " (footer)");
  const auto summary_start = footer.get<std::uint64_t>();
  footer.get<std::uint64_t>();  // summary_offset_start: we read the summary sequentially
  const auto summary_crc = footer.get<std::uint32_t>();
  if (summary_start == 0 || summary_start > footer_at)
    throw LogError(name + ": the footer points at no summary; run `tunnelslam log recover`");
  const auto covered = bytes.subspan(summary_start, footer_at + detail::kRecordPrefix + 16 - summary_start);
  if (summary_crc != 0 && detail::crc32(covered) != summary_crc)
    throw LogError(name + ": summary CRC mismatch (summary at offset " + std::to_string(summary_start) +
                   " is corrupt); run `tunnelslam log recover`");
  readSummary(summary_start, footer_at);
}

void McapReader::readSummary(std::uint64_t summary_start, std::uint64_t summary_end) {
  const auto bytes = file_->bytes();
  const std::string name = path_.string();
  ByteReader summary(bytes.subspan(summary_start, summary_end - summary_start), name + " (summary)");
  while (summary.remaining() > 0) {
    const std::uint64_t at = summary_start + summary.position();
    const auto op = static_cast<Opcode>(summary.get<std::uint8_t>());
    ByteReader body(summary.bytes(summary.get<std::uint64_t>()), name + ": record at offset " + std::to_string(at));
    switch (op) {
      case Opcode::schema: {
        Schema s = detail::readSchema(body);
        schemas_[s.id] = std::move(s);
        break;
      }
      case Opcode::channel: {
        Channel c = detail::readChannel(body);
        channels_[c.id] = std::move(c);
        break;
      }
      case Opcode::chunk_index: chunk_indexes_.push_back(detail::readChunkIndex(body)); break;
      case Opcode::statistics: statistics_ = detail::readStatistics(body); break;
      case Opcode::metadata_index: {
        const auto offset = body.get<std::uint64_t>();
        const auto length = body.get<std::uint64_t>();
        if (!detail::rangeFits(offset, length, bytes.size()) || length < detail::kRecordPrefix)
          body.fail("metadata index points outside the file");
        ByteReader record(bytes.subspan(offset + detail::kRecordPrefix, length - detail::kRecordPrefix),
                          name + ": metadata at offset " + std::to_string(offset));
        metadata_.push_back(detail::readMetadata(record));
        break;
      }
      default: break;  // summary offsets and record types we do not use
    }
  }
}

const Channel* McapReader::channelByTopic(std::string_view topic) const noexcept {
  for (const auto& [id, channel] : channels_)
    if (channel.topic == topic) return &channel;
  return nullptr;
}

std::vector<Message> McapReader::readChunk(const ChunkIndex& chunk) const {
  const auto bytes = file_->bytes();
  const std::string where = path_.string() + ": chunk at offset " + std::to_string(chunk.chunk_start_offset);
  if (!detail::rangeFits(chunk.chunk_start_offset, chunk.chunk_length, bytes.size()) ||
      chunk.chunk_length < detail::kRecordPrefix)
    throw LogError(where + " lies outside the file");
  ByteReader record(bytes.subspan(chunk.chunk_start_offset, chunk.chunk_length), where);
  if (record.get<std::uint8_t>() != static_cast<std::uint8_t>(Opcode::chunk)) record.fail("not a Chunk record");
  ByteReader body(record.bytes(record.get<std::uint64_t>()), where);
  return detail::unpackChunk(detail::readChunkBody(body), where);
}

McapReader::MessageIndexes McapReader::readMessageIndexes(const ChunkIndex& chunk) const {
  const auto bytes = file_->bytes();
  MessageIndexes indexes;
  for (const auto& [channel_id, offset] : chunk.message_index_offsets) {
    const std::string where = path_.string() + ": message index at offset " + std::to_string(offset);
    if (offset > bytes.size()) throw LogError(where + " lies outside the file");
    ByteReader record(bytes.subspan(offset), where);
    if (record.get<std::uint8_t>() != static_cast<std::uint8_t>(Opcode::message_index))
      record.fail("not a Message Index record");
    ByteReader body(record.bytes(record.get<std::uint64_t>()), where);
    if (body.get<std::uint16_t>() != channel_id) body.fail("channel id differs from the chunk index");
    ByteReader entries(body.bytes(body.get<std::uint32_t>()), where);
    auto& list = indexes[channel_id];
    while (entries.remaining() > 0) {
      const auto log_time = entries.get<std::uint64_t>();
      list.emplace_back(log_time, entries.get<std::uint64_t>());
    }
  }
  return indexes;
}

MessageCursor::MessageCursor(const McapReader& reader, std::set<std::uint16_t> channel_ids)
    : reader_(reader), channel_ids_(std::move(channel_ids)), chunks_(reader.chunkIndexes()) {
  std::stable_sort(chunks_.begin(), chunks_.end(), [](const ChunkIndex& a, const ChunkIndex& b) {
    return a.message_start_time != b.message_start_time ? a.message_start_time < b.message_start_time
                                                        : a.chunk_start_offset < b.chunk_start_offset;
  });
}

void MessageCursor::loadChunk() {
  for (Message& m : reader_.readChunk(chunks_[next_chunk_++])) {
    if (!channel_ids_.empty() && !channel_ids_.count(m.channel_id)) continue;
    const auto time = m.log_time;
    pending_.push({time, order_++, std::make_shared<Message>(std::move(m))});
  }
}

std::optional<Message> MessageCursor::next() {
  // A chunk not yet read may hold a message earlier than the earliest pending one.
  while (next_chunk_ < chunks_.size() &&
         (pending_.empty() || chunks_[next_chunk_].message_start_time <= pending_.top().log_time))
    loadChunk();
  if (pending_.empty()) return std::nullopt;
  Message m = std::move(*pending_.top().message);
  pending_.pop();
  return m;
}

}  // namespace tslam::hal::log
