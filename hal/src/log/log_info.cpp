#include "tslam/hal/log/log_info.hpp"

#include <algorithm>
#include <map>

namespace tslam::hal::log {

namespace {

using Times = std::vector<std::uint64_t>;

// Each message's Message record size: the distance to the next record in
// the chunk (messages of every channel interleave there), or to the end.
void addChunk(const McapReader::MessageIndexes& indexes, std::uint64_t uncompressed_size,
              std::map<std::uint16_t, Times>& times, std::map<std::uint16_t, std::uint64_t>& bytes) {
  std::vector<std::pair<std::uint64_t, std::uint16_t>> by_offset;  // offset, channel
  for (const auto& [channel, entries] : indexes)
    for (const auto& [log_time, offset] : entries) {
      times[channel].push_back(log_time);
      by_offset.emplace_back(offset, channel);
    }
  std::sort(by_offset.begin(), by_offset.end());
  for (std::size_t i = 0; i < by_offset.size(); ++i) {
    const std::uint64_t end = i + 1 < by_offset.size() ? by_offset[i + 1].first : uncompressed_size;
    bytes[by_offset[i].second] += end - by_offset[i].first;
  }
}

void addChunkByReading(const std::vector<Message>& messages, std::map<std::uint16_t, Times>& times,
                       std::map<std::uint16_t, std::uint64_t>& bytes) {
  constexpr std::uint64_t kMessageRecordOverhead = 9 + 2 + 4 + 8 + 8;
  for (const Message& m : messages) {
    times[m.channel_id].push_back(m.log_time);
    bytes[m.channel_id] += kMessageRecordOverhead + m.data.size();
  }
}

void measureTiming(Times& t, const LogInfoOptions& options, ChannelInfo& info) {
  if (t.empty()) return;
  std::sort(t.begin(), t.end());
  info.first_ns = t.front();
  info.last_ns = t.back();
  if (t.size() < 2) return;
  const double span_s = static_cast<double>(t.back() - t.front()) * 1e-9;
  info.rate_hz = span_s > 0 ? static_cast<double>(t.size() - 1) / span_s : 0.0;
  std::vector<std::uint64_t> intervals(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) intervals[i - 1] = t[i] - t[i - 1];
  std::vector<std::uint64_t> sorted = intervals;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  info.median_interval_s = static_cast<double>(sorted[sorted.size() / 2]) * 1e-9;
  const double threshold_s = std::max(options.gap_factor * info.median_interval_s, options.min_gap_s);
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    const double length_s = static_cast<double>(intervals[i]) * 1e-9;
    if (length_s <= threshold_s) continue;
    ++info.gap_count;
    info.longest_gap_s = std::max(info.longest_gap_s, length_s);
    if (info.gaps.size() < options.max_gaps_listed) info.gaps.push_back({t[i], length_s});
  }
}

// The last tslam.recorder metadata record: drop counts per topic, stop reason.
void readRecorderMetadata(const McapReader& reader, LogInfo& info) {
  for (const Metadata& m : reader.metadata()) {
    if (m.name != "tslam.recorder") continue;
    for (ChannelInfo& c : info.channels)
      if (const auto it = m.entries.find("dropped " + c.topic); it != m.entries.end())
        c.dropped = std::stoull(it->second);
    if (const auto it = m.entries.find("stop_reason"); it != m.entries.end()) info.stop_reason = it->second;
  }
}

}  // namespace

LogInfo describeLog(const McapReader& reader, const LogInfoOptions& options) {
  LogInfo info;
  info.path = reader.path().string();
  info.file_bytes = reader.fileSize();
  info.profile = reader.profile();
  info.library = reader.library();
  const Statistics& stats = reader.statistics();
  info.messages = stats.message_count;
  info.chunks = static_cast<std::uint32_t>(reader.chunkIndexes().size());
  info.start_ns = stats.message_start_time;
  info.end_ns = stats.message_end_time;

  std::map<std::uint16_t, Times> times;
  std::map<std::uint16_t, std::uint64_t> bytes;
  for (const ChunkIndex& chunk : reader.chunkIndexes()) {
    const std::string name = chunk.compression == Compression::none ? "none" : compressionName(chunk.compression);
    info.compression = info.compression.empty() || info.compression == name ? name : "mixed";
    info.uncompressed_bytes += chunk.uncompressed_size;
    if (chunk.message_index_offsets.empty())
      addChunkByReading(reader.readChunk(chunk), times, bytes);  // a writer that wrote no indexes
    else
      addChunk(reader.readMessageIndexes(chunk), chunk.uncompressed_size, times, bytes);
  }
  for (const auto& [id, channel] : reader.channels()) {
    ChannelInfo c;
    c.id = id;
    c.topic = channel.topic;
    c.message_encoding = channel.message_encoding;
    if (const auto s = reader.schemas().find(channel.schema_id); s != reader.schemas().end())
      c.schema_name = s->second.name;
    Times& t = times[id];
    c.messages = t.size();
    c.record_bytes = bytes[id];
    measureTiming(t, options, c);
    info.channels.push_back(std::move(c));
  }
  readRecorderMetadata(reader, info);
  return info;
}

}  // namespace tslam::hal::log
