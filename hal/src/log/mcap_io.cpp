#include "mcap_io.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <functional>
#include <memory>

namespace tslam::hal::log {

const char* compressionName(Compression compression) noexcept {
  switch (compression) {
    case Compression::zstd: return "zstd";
    case Compression::lz4: return "lz4";
    case Compression::none: break;
  }
  return "";
}

Compression compressionFromName(const std::string& name) {
  if (name.empty() || name == "none") return Compression::none;
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  throw LogError("unknown chunk compression '" + name + "' (known: zstd, lz4, none)");
}

}  // namespace tslam::hal::log

namespace tslam::hal::log::detail {

namespace {

std::array<std::uint32_t, 256> makeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

std::vector<std::uint8_t> compressZstd(std::span<const std::uint8_t> raw, int level) {
  std::vector<std::uint8_t> out(ZSTD_compressBound(raw.size()));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) throw LogError(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

std::vector<std::uint8_t> compressLz4(std::span<const std::uint8_t> raw) {
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.contentSize = raw.size();
  std::vector<std::uint8_t> out(LZ4F_compressFrameBound(raw.size(), &prefs));
  const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), raw.data(), raw.size(), &prefs);
  if (LZ4F_isError(n)) throw LogError(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
  out.resize(n);
  return out;
}

// The most a codec can expand its input: lz4 spends at least one byte per
// 255 output bytes of a match; a zstd RLE block is 4 bytes for 128 KiB. A
// chunk header claiming more is corrupt, whatever the data says.
std::uint64_t maxUncompressed(Compression compression, std::uint64_t packed_size) {
  constexpr std::uint64_t kFrameSlack = 1u << 10;
  const std::uint64_t ratio = compression == Compression::lz4 ? 255 : compression == Compression::zstd ? 32768 : 1;
  return packed_size > (UINT64_MAX - kFrameSlack) / ratio ? UINT64_MAX : packed_size * ratio + kFrameSlack;
}

// One call of a streaming decoder: consumes up to `in_n` bytes, writes up to
// `out_n`, sets both to what it did; true once the data is complete.
using DecodeStep = std::function<bool(std::uint8_t* out, std::size_t& out_n, const std::uint8_t* in, std::size_t& in_n)>;

// Runs `step` into a buffer that grows with what the data really decompresses
// to, never past `size`: a header's size alone allocates nothing.
std::vector<std::uint8_t> decodeBounded(std::span<const std::uint8_t> packed, std::uint64_t size, const DecodeStep& step,
                                        const std::string& where, const char* codec) {
  std::vector<std::uint8_t> out(std::min<std::uint64_t>(size, 4 * packed.size() + (1u << 16)));
  std::size_t in_at = 0, out_at = 0;
  for (;;) {
    if (out_at == out.size() && out.size() < size) out.resize(std::min<std::uint64_t>(size, 2 * out.size()));
    std::size_t in_n = packed.size() - in_at, out_n = out.size() - out_at;
    const bool done = step(out.data() + out_at, out_n, packed.data() + in_at, in_n);
    in_at += in_n;
    out_at += out_n;
    if (done && in_at == packed.size()) break;
    if (in_n == 0 && out_n == 0) {
      if (out_at == size) throw LogError(where + ": " + codec + " data decompresses to more than the chunk header's " +
                                         std::to_string(size) + " bytes");
      throw LogError(where + ": " + codec + " data ends early");
    }
  }
  if (out_at != size)
    throw LogError(where + ": " + codec + " data decompresses to " + std::to_string(out_at) +
                   " bytes, the chunk header says " + std::to_string(size));
  return out;
}

std::vector<std::uint8_t> decompressZstd(std::span<const std::uint8_t> packed, std::uint64_t size,
                                         const std::string& where) {
  const unsigned long long declared = ZSTD_getFrameContentSize(packed.data(), packed.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) throw LogError(where + ": zstd data is corrupt (bad frame header)");
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != size)
    throw LogError(where + ": zstd frame holds " + std::to_string(declared) + " bytes, the chunk header says " +
                   std::to_string(size));
  std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
  if (!ctx) throw LogError(where + ": cannot create a zstd decoder");
  return decodeBounded(
      packed, size,
      [&](std::uint8_t* out, std::size_t& out_n, const std::uint8_t* in, std::size_t& in_n) {
        ZSTD_outBuffer o{out, out_n, 0};
        ZSTD_inBuffer i{in, in_n, 0};
        const std::size_t hint = ZSTD_decompressStream(ctx.get(), &o, &i);
        if (ZSTD_isError(hint)) throw LogError(where + ": zstd data is corrupt (" + ZSTD_getErrorName(hint) + ")");
        out_n = o.pos;
        in_n = i.pos;
        return hint == 0;  // a frame is complete
      },
      where, "zstd");
}

std::vector<std::uint8_t> decompressLz4(std::span<const std::uint8_t> packed, std::uint64_t size,
                                        const std::string& where) {
  LZ4F_dctx* raw_ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw_ctx, LZ4F_VERSION)))
    throw LogError(where + ": cannot create an lz4 decoder");
  std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(raw_ctx, LZ4F_freeDecompressionContext);
  return decodeBounded(
      packed, size,
      [&](std::uint8_t* out, std::size_t& out_n, const std::uint8_t* in, std::size_t& in_n) {
        const std::size_t hint = LZ4F_decompress(ctx.get(), out, &out_n, in, &in_n, nullptr);
        if (LZ4F_isError(hint)) throw LogError(where + ": lz4 data is corrupt (" + LZ4F_getErrorName(hint) + ")");
        return hint == 0;  // frame complete
      },
      where, "lz4");
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) noexcept {
  static const std::array<std::uint32_t, 256> table = makeCrcTable();
  std::uint32_t c = ~crc;
  for (const std::uint8_t b : bytes) c = table[(c ^ b) & 0xFFu] ^ (c >> 8);
  return ~c;
}

std::vector<std::uint8_t> compress(Compression compression, std::span<const std::uint8_t> raw, int zstd_level) {
  switch (compression) {
    case Compression::zstd: return compressZstd(raw, zstd_level);
    case Compression::lz4: return compressLz4(raw);
    case Compression::none: break;
  }
  return {raw.begin(), raw.end()};
}

std::vector<std::uint8_t> decompress(Compression compression, std::span<const std::uint8_t> packed, std::uint64_t size,
                                     const std::string& where) {
  if (size > maxUncompressed(compression, packed.size()))
    throw LogError(where + ": implausible uncompressed chunk size " + std::to_string(size) + " for " +
                   std::to_string(packed.size()) + " bytes of " +
                   (compression == Compression::none ? "uncompressed" : compressionName(compression)) + " data");
  switch (compression) {
    case Compression::zstd: return decompressZstd(packed, size, where);
    case Compression::lz4: return decompressLz4(packed, size, where);
    case Compression::none: break;
  }
  if (packed.size() != size) throw LogError(where + ": uncompressed chunk size does not match its header");
  return {packed.begin(), packed.end()};
}

void ByteWriter::stringMap(const std::map<std::string, std::string>& m) {
  const auto at = out_.size();
  put(std::uint32_t{0});
  for (const auto& [k, v] : m) {
    string(k);
    string(v);
  }
  const auto length = static_cast<std::uint32_t>(out_.size() - at - 4);
  std::memcpy(out_.data() + at, &length, 4);
}

void ByteWriter::idMap(const std::map<std::uint16_t, std::uint64_t>& m) {
  put(static_cast<std::uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    put(k);
    put(v);
  }
}

void ByteReader::fail(const std::string& why) const { throw LogError(what_ + ": " + why); }

std::map<std::string, std::string> ByteReader::stringMap() {
  ByteReader inner(bytes(get<std::uint32_t>()), what_);
  std::map<std::string, std::string> m;
  while (inner.remaining() > 0) {
    std::string k = inner.string();
    m[std::move(k)] = inner.string();
  }
  return m;
}

std::map<std::uint16_t, std::uint64_t> ByteReader::idMap() {
  ByteReader inner(bytes(get<std::uint32_t>()), what_);
  std::map<std::uint16_t, std::uint64_t> m;
  while (inner.remaining() > 0) {
    const auto k = inner.get<std::uint16_t>();
    m[k] = inner.get<std::uint64_t>();
  }
  return m;
}

void writeSchema(ByteWriter& w, const Schema& s) {
  const auto at = w.beginRecord(Opcode::schema);
  w.put(s.id);
  w.string(s.name);
  w.string(s.encoding);
  w.string(s.data);  // uint32 length-prefixed bytes: same layout as a string
  w.endRecord(at);
}

void writeChannel(ByteWriter& w, const Channel& c) {
  const auto at = w.beginRecord(Opcode::channel);
  w.put(c.id);
  w.put(c.schema_id);
  w.string(c.topic);
  w.string(c.message_encoding);
  w.stringMap(c.metadata);
  w.endRecord(at);
}

void writeMessage(ByteWriter& w, const Message& m) {
  const auto at = w.beginRecord(Opcode::message);
  w.put(m.channel_id);
  w.put(m.sequence);
  w.put(m.log_time);
  w.put(m.publish_time);
  w.bytes(m.data);
  w.endRecord(at);
}

void writeChunkIndex(ByteWriter& w, const ChunkIndex& c) {
  const auto at = w.beginRecord(Opcode::chunk_index);
  w.put(c.message_start_time);
  w.put(c.message_end_time);
  w.put(c.chunk_start_offset);
  w.put(c.chunk_length);
  w.idMap(c.message_index_offsets);
  w.put(c.message_index_length);
  w.string(compressionName(c.compression));
  w.put(c.compressed_size);
  w.put(c.uncompressed_size);
  w.endRecord(at);
}

void writeStatistics(ByteWriter& w, const Statistics& s) {
  const auto at = w.beginRecord(Opcode::statistics);
  w.put(s.message_count);
  w.put(s.schema_count);
  w.put(s.channel_count);
  w.put(s.attachment_count);
  w.put(s.metadata_count);
  w.put(s.chunk_count);
  w.put(s.message_start_time);
  w.put(s.message_end_time);
  w.idMap(s.channel_message_counts);
  w.endRecord(at);
}

void writeMetadata(ByteWriter& w, const Metadata& m) {
  const auto at = w.beginRecord(Opcode::metadata);
  w.string(m.name);
  w.stringMap(m.entries);
  w.endRecord(at);
}

Schema readSchema(ByteReader& r) {
  Schema s;
  s.id = r.get<std::uint16_t>();
  s.name = r.string();
  s.encoding = r.string();
  s.data = r.string();
  return s;
}

Channel readChannel(ByteReader& r) {
  Channel c;
  c.id = r.get<std::uint16_t>();
  c.schema_id = r.get<std::uint16_t>();
  c.topic = r.string();
  c.message_encoding = r.string();
  c.metadata = r.stringMap();
  return c;
}

Message readMessage(ByteReader& r) {
  Message m;
  m.channel_id = r.get<std::uint16_t>();
  m.sequence = r.get<std::uint32_t>();
  m.log_time = r.get<std::uint64_t>();
  m.publish_time = r.get<std::uint64_t>();
  const auto data = r.rest();
  m.data.assign(data.begin(), data.end());
  return m;
}

ChunkIndex readChunkIndex(ByteReader& r) {
  ChunkIndex c;
  c.message_start_time = r.get<std::uint64_t>();
  c.message_end_time = r.get<std::uint64_t>();
  c.chunk_start_offset = r.get<std::uint64_t>();
  c.chunk_length = r.get<std::uint64_t>();
  c.message_index_offsets = r.idMap();
  c.message_index_length = r.get<std::uint64_t>();
  c.compression = compressionFromName(r.string());
  c.compressed_size = r.get<std::uint64_t>();
  c.uncompressed_size = r.get<std::uint64_t>();
  return c;
}

Statistics readStatistics(ByteReader& r) {
  Statistics s;
  s.message_count = r.get<std::uint64_t>();
  s.schema_count = r.get<std::uint16_t>();
  s.channel_count = r.get<std::uint32_t>();
  s.attachment_count = r.get<std::uint32_t>();
  s.metadata_count = r.get<std::uint32_t>();
  s.chunk_count = r.get<std::uint32_t>();
  s.message_start_time = r.get<std::uint64_t>();
  s.message_end_time = r.get<std::uint64_t>();
  s.channel_message_counts = r.idMap();
  return s;
}

Metadata readMetadata(ByteReader& r) {
  Metadata m;
  m.name = r.string();
  m.entries = r.stringMap();
  return m;
}

ChunkBody readChunkBody(ByteReader& r) {
  ChunkBody c;
  c.message_start_time = r.get<std::uint64_t>();
  c.message_end_time = r.get<std::uint64_t>();
  c.uncompressed_size = r.get<std::uint64_t>();
  c.uncompressed_crc = r.get<std::uint32_t>();
  const std::string compression = r.string();
  try {
    c.compression = compressionFromName(compression);
  } catch (const LogError& e) {
    r.fail(e.what());
  }
  c.records = r.bytes(r.get<std::uint64_t>());
  return c;
}

std::vector<Message> unpackChunk(const ChunkBody& chunk, const std::string& where, std::vector<Schema>* schemas,
                                 std::vector<Channel>* channels) {
  const std::vector<std::uint8_t> raw = decompress(chunk.compression, chunk.records, chunk.uncompressed_size, where);
  if (chunk.uncompressed_crc != 0 && crc32(raw) != chunk.uncompressed_crc)
    throw LogError(where + ": chunk CRC mismatch (data corrupt)");
  std::vector<Message> messages;
  ByteReader records(raw, where);
  while (records.remaining() > 0) {
    const auto op = static_cast<Opcode>(records.get<std::uint8_t>());
    const auto length = records.get<std::uint64_t>();
    ByteReader body(records.bytes(length), where + " (record at chunk offset " +
                                               std::to_string(records.position() - length - kRecordPrefix) + ")");
    if (op == Opcode::message) messages.push_back(readMessage(body));
    if (op == Opcode::schema && schemas) schemas->push_back(readSchema(body));
    if (op == Opcode::channel && channels) channels->push_back(readChannel(body));
  }
  return messages;
}

}  // namespace tslam::hal::log::detail
