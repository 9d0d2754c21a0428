#include "tslam/hal/log/recover.hpp"

#include <algorithm>
#include <new>
#include <set>

#include "mcap_io.hpp"
#include "tslam/hal/log/mcap_reader.hpp"

namespace tslam::hal::log {

using detail::ByteReader;
using detail::kRecordPrefix;

namespace {

std::uint64_t lengthAt(std::span<const std::uint8_t> bytes, std::uint64_t pos) {
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + pos + 1, 8);
  return length;
}

bool fits(std::span<const std::uint8_t> bytes, std::uint64_t pos) {
  return bytes.size() - pos >= kRecordPrefix && lengthAt(bytes, pos) <= bytes.size() - pos - kRecordPrefix;
}

// A chunk record at `pos` that parses and passes its CRC.
bool validChunkAt(std::span<const std::uint8_t> bytes, std::uint64_t pos) {
  if (bytes[pos] != static_cast<std::uint8_t>(Opcode::chunk) || !fits(bytes, pos)) return false;
  try {
    ByteReader body(bytes.subspan(pos + kRecordPrefix, lengthAt(bytes, pos)), "resync");
    const detail::ChunkBody chunk = detail::readChunkBody(body);
    if (body.remaining() != 0 || chunk.uncompressed_crc == 0) return false;
    detail::unpackChunk(chunk, "resync");
    return true;
  } catch (const LogError&) {
    return false;
  } catch (const std::bad_alloc&) {
    return false;
  }
}

std::optional<std::uint64_t> nextValidChunk(std::span<const std::uint8_t> bytes, std::uint64_t from) {
  for (std::uint64_t p = from; p + kRecordPrefix <= bytes.size(); ++p)
    if (validChunkAt(bytes, p)) return p;
  return std::nullopt;
}

class Recovery {
 public:
  Recovery(std::span<const std::uint8_t> bytes, const std::filesystem::path& in, const std::filesystem::path& out,
           const McapWriterOptions& options)
      : bytes_(bytes), name_(in.string()), writer_(out, options) {
    report_.input_bytes = bytes.size();
  }

  RecoveryReport run() {
    std::uint64_t pos = sizeof(detail::kMagic);
    while (pos < bytes_.size()) {
      const bool known_opcode = bytes_[pos] >= 0x01 && bytes_[pos] <= 0x0F;
      if (!known_opcode || !fits(bytes_, pos)) {
        if (!resync(pos, known_opcode ? "record length runs past the end of the file" : "not a record")) break;
        continue;
      }
      const auto op = static_cast<Opcode>(bytes_[pos]);
      const std::uint64_t length = lengthAt(bytes_, pos);
      if (op == Opcode::data_end) {
        report_.had_data_end = true;
        break;
      }
      const std::uint64_t next = pos + kRecordPrefix + length;
      const bool ok = handle(op, pos, bytes_.subspan(pos + kRecordPrefix, length));
      // A corrupt record whose length leads nowhere plausible: its length
      // itself may be damaged, so look for the next chunk right after it.
      const bool plausible_next =
          next == bytes_.size() || (bytes_[next] >= 0x01 && bytes_[next] <= 0x0F && fits(bytes_, next));
      if (!ok && !plausible_next) {
        const std::string reason = report_.corrupt.back().reason;
        report_.corrupt.pop_back();
        if (!resync(pos, reason)) break;
        continue;
      }
      pos = next;
    }
    // Ended on a record boundary without Data End: cut there.
    if (!report_.had_data_end && !report_.truncated_at)
      report_.truncated_at = std::min<std::uint64_t>(pos, bytes_.size());
    writer_.close();
    return report_;
  }

 private:
  // Skips garbage at `pos` up to the next valid chunk; false if there is none
  // (the file was cut there).
  bool resync(std::uint64_t& pos, const std::string& why) {
    const auto next = nextValidChunk(bytes_, pos + 1);
    if (!next) {
      report_.truncated_at = pos;
      return false;
    }
    report_.corrupt.push_back({pos, *next - pos, why});
    pos = *next;
    return true;
  }

  bool handle(Opcode op, std::uint64_t pos, std::span<const std::uint8_t> body_bytes) {
    const std::string where = name_ + ": offset " + std::to_string(pos);
    ByteReader body(body_bytes, where);
    try {
      switch (op) {
        case Opcode::schema: addSchema(detail::readSchema(body)); break;
        case Opcode::channel: addChannel(detail::readChannel(body)); break;
        case Opcode::message: writeMessage(detail::readMessage(body)); break;
        case Opcode::metadata: writer_.addMetadata(detail::readMetadata(body)); break;
        case Opcode::chunk: recoverChunk(body, where); break;
        default: break;  // indexes are rebuilt; header already read
      }
    } catch (const LogError& e) {
      report_.corrupt.push_back({pos, kRecordPrefix + body_bytes.size(), e.what()});
      return false;
    } catch (const std::bad_alloc&) {  // one record too big for this machine: skip it, keep the rest
      report_.corrupt.push_back({pos, kRecordPrefix + body_bytes.size(), where + ": record too large to hold in memory"});
      return false;
    }
    return true;
  }

  void recoverChunk(ByteReader& body, const std::string& where) {
    std::vector<Schema> schemas;
    std::vector<Channel> channels;
    const std::vector<Message> messages = detail::unpackChunk(detail::readChunkBody(body), where, &schemas, &channels);
    for (Schema& s : schemas) addSchema(std::move(s));
    for (Channel& c : channels) addChannel(std::move(c));
    for (const Message& m : messages) writeMessage(m);
    ++report_.chunks;
  }

  void addSchema(Schema s) {
    if (s.id != 0 && schema_ids_.insert(s.id).second) writer_.addSchema(std::move(s));
  }
  void addChannel(Channel c) {
    if (channel_ids_.insert(c.id).second) writer_.addChannel(std::move(c));
  }
  void writeMessage(const Message& m) {
    if (!channel_ids_.count(m.channel_id)) {
      ++report_.orphan_messages;
      return;
    }
    writer_.write(m);
    ++report_.messages;
  }

  std::span<const std::uint8_t> bytes_;
  std::string name_;
  McapWriter writer_;
  RecoveryReport report_;
  std::set<std::uint16_t> schema_ids_, channel_ids_;
};

}  // namespace

RecoveryReport recoverLog(const std::filesystem::path& in, const std::filesystem::path& out,
                          McapWriterOptions options) {
  if (std::filesystem::exists(out) && std::filesystem::equivalent(in, out))
    throw LogError(out.string() + ": recovery must write a new file, not overwrite its input");
  const MappedFile file(in);
  const auto bytes = file.bytes();
  if (bytes.size() < sizeof(detail::kMagic) ||
      !std::equal(std::begin(detail::kMagic), std::end(detail::kMagic), bytes.begin()))
    throw LogError(in.string() + ": not an MCAP file (bad magic at offset 0): nothing to recover");
  return Recovery(bytes, in, out, options).run();
}

}  // namespace tslam::hal::log
