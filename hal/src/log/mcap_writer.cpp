#include "tslam/hal/log/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "mcap_io.hpp"

namespace tslam::hal::log {

using detail::ByteWriter;

namespace {
std::string sysError(const std::filesystem::path& path, const char* what) {
  return path.string() + ": " + what + ": " + std::strerror(errno);
}
}  // namespace

McapWriter::McapWriter(std::filesystem::path path, McapWriterOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  if (options_.chunk_size_bytes == 0) options_.chunk_size_bytes = 1;
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw LogError(sysError(path_, "cannot create log file"));
  out_.assign(std::begin(detail::kMagic), std::end(detail::kMagic));
  ByteWriter w(out_);
  const auto at = w.beginRecord(Opcode::header);
  w.string(options_.profile);
  w.string(options_.library);
  w.endRecord(at);
  chunk_.reserve(options_.chunk_size_bytes + 4096);
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (const std::exception&) {
    if (fd_ >= 0) ::close(fd_);
  }
}

std::uint16_t McapWriter::addSchema(Schema schema) {
  if (schema.id == 0) schema.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  ByteWriter w(out_);
  detail::writeSchema(w, schema);
  schemas_.push_back(std::move(schema));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::addChannel(Channel channel) {
  if (channel.id == 0) channel.id = static_cast<std::uint16_t>(channels_.size() + 1);
  ByteWriter w(out_);
  detail::writeChannel(w, channel);
  channels_.push_back(std::move(channel));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

void McapWriter::addMetadata(const Metadata& metadata) {
  const std::uint64_t offset = file_offset_ + out_.size();
  ByteWriter w(out_);
  detail::writeMetadata(w, metadata);
  metadata_spans_.emplace_back(offset, file_offset_ + out_.size() - offset);
  metadata_names_.push_back(metadata.name);
  stats_.metadata_count = static_cast<std::uint32_t>(metadata_spans_.size());
}

void McapWriter::write(const Message& message) {
  if (fd_ < 0) throw LogError(path_.string() + ": write after close");
  const bool known =
      std::any_of(channels_.begin(), channels_.end(), [&](const Channel& c) { return c.id == message.channel_id; });
  if (!known) throw LogError(path_.string() + ": message on unknown channel " + std::to_string(message.channel_id));
  if (chunk_index_.empty()) chunk_start_time_ = chunk_end_time_ = message.log_time;
  chunk_start_time_ = std::min(chunk_start_time_, message.log_time);
  chunk_end_time_ = std::max(chunk_end_time_, message.log_time);
  chunk_index_[message.channel_id].emplace_back(message.log_time, chunk_.size());
  ByteWriter w(chunk_);
  detail::writeMessage(w, message);

  if (stats_.message_count == 0) stats_.message_start_time = stats_.message_end_time = message.log_time;
  stats_.message_start_time = std::min(stats_.message_start_time, message.log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, message.log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[message.channel_id];
  if (chunk_.size() >= options_.chunk_size_bytes) closeChunk();
}

void McapWriter::closeChunk() {
  if (chunk_index_.empty()) return;
  const std::vector<std::uint8_t> packed = detail::compress(options_.compression, chunk_, options_.zstd_level);
  ChunkIndex index;
  index.message_start_time = chunk_start_time_;
  index.message_end_time = chunk_end_time_;
  index.chunk_start_offset = file_offset_ + out_.size();
  index.compression = options_.compression;
  index.compressed_size = packed.size();
  index.uncompressed_size = chunk_.size();

  ByteWriter w(out_);
  const auto at = w.beginRecord(Opcode::chunk);
  w.put(chunk_start_time_);
  w.put(chunk_end_time_);
  w.put(std::uint64_t{chunk_.size()});
  w.put(detail::crc32(chunk_));
  w.string(compressionName(options_.compression));
  w.put(std::uint64_t{packed.size()});
  w.bytes(packed);
  w.endRecord(at);
  index.chunk_length = file_offset_ + out_.size() - index.chunk_start_offset;

  const std::uint64_t indexes_start = file_offset_ + out_.size();
  for (const auto& [channel_id, entries] : chunk_index_) {
    index.message_index_offsets[channel_id] = file_offset_ + out_.size();
    const auto mi = w.beginRecord(Opcode::message_index);
    w.put(channel_id);
    w.put(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      w.put(time);
      w.put(offset);
    }
    w.endRecord(mi);
  }
  index.message_index_length = file_offset_ + out_.size() - indexes_start;
  for (const auto& [channel_id, entries] : chunk_index_) undrained_[channel_id] += entries.size();
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  drain();
}

void McapWriter::drain() {
  data_crc_ = detail::crc32(out_, data_crc_);
  std::size_t at = 0;
  while (at < out_.size()) {
    const ssize_t n = ::write(fd_, out_.data() + at, out_.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw LogError(sysError(path_, "write failed"));
    at += static_cast<std::size_t>(n);
  }
  file_offset_ += out_.size();
  out_.clear();
  for (const auto& [channel_id, count] : undrained_) on_disk_[channel_id] += count;
  undrained_.clear();
}

void McapWriter::flush() {
  if (fd_ < 0) return;
  closeChunk();
  drain();
}

void McapWriter::sync() {
  flush();
  if (fd_ >= 0 && ::fdatasync(fd_) != 0) throw LogError(sysError(path_, "fdatasync failed"));
}

void McapWriter::close() {
  if (fd_ < 0) return;
  flush();
  writeSummaryAndFooter();
  const int fd = fd_;
  fd_ = -1;
  if (::fsync(fd) != 0 || ::close(fd) != 0) throw LogError(sysError(path_, "closing the log failed"));
}

void McapWriter::writeSummaryAndFooter() {
  ByteWriter w(out_);
  const auto end = w.beginRecord(Opcode::data_end);
  w.put(data_crc_);
  w.endRecord(end);
  const std::uint64_t summary_start = file_offset_ + out_.size();
  std::vector<std::tuple<Opcode, std::uint64_t, std::uint64_t>> groups;
  const auto group = [&](Opcode op, const auto& write_all) {
    const std::uint64_t start = file_offset_ + out_.size();
    write_all();
    if (file_offset_ + out_.size() > start) groups.emplace_back(op, start, file_offset_ + out_.size() - start);
  };
  group(Opcode::schema, [&] {
    for (const auto& s : schemas_) detail::writeSchema(w, s);
  });
  group(Opcode::channel, [&] {
    for (const auto& c : channels_) detail::writeChannel(w, c);
  });
  group(Opcode::chunk_index, [&] {
    for (const auto& c : chunk_indexes_) detail::writeChunkIndex(w, c);
  });
  group(Opcode::metadata_index, [&] {
    for (std::size_t i = 0; i < metadata_spans_.size(); ++i) {
      const auto at = w.beginRecord(Opcode::metadata_index);
      w.put(metadata_spans_[i].first);
      w.put(metadata_spans_[i].second);
      w.string(metadata_names_[i]);
      w.endRecord(at);
    }
  });
  group(Opcode::statistics, [&] { detail::writeStatistics(w, stats_); });
  const std::uint64_t summary_offset_start = file_offset_ + out_.size();
  for (const auto& [op, start, length] : groups) {
    const auto at = w.beginRecord(Opcode::summary_offset);
    w.put(static_cast<std::uint8_t>(op));
    w.put(start);
    w.put(length);
    w.endRecord(at);
  }
  const std::size_t summary_in_buffer = static_cast<std::size_t>(summary_start - file_offset_);
  // The footer's length is written up front: the summary CRC covers it.
  w.put(static_cast<std::uint8_t>(Opcode::footer));
  w.put(std::uint64_t{20});
  w.put(summary_start);
  w.put(summary_offset_start);
  const std::span<const std::uint8_t> covered(out_.data() + summary_in_buffer, out_.size() - summary_in_buffer);
  w.put(detail::crc32(covered));
  w.bytes(detail::kMagic);
  drain();
}

}  // namespace tslam::hal::log
