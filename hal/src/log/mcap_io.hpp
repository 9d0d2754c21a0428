#pragma once
// Internal to the field log: little-endian byte serialization, CRC-32 and
// chunk compression, and the (de)serialization of each MCAP record body.
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tslam/hal/log/mcap_types.hpp"

namespace tslam::hal::log::detail {

static_assert(std::endian::native == std::endian::little, "the log codec assumes a little-endian host");

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
inline constexpr std::size_t kRecordPrefix = 9;           // opcode + uint64 length
inline constexpr std::size_t kFooterRecordSize = 9 + 20;  // prefix + two uint64 + uint32

// Whether [offset, offset + length) lies inside `size` bytes, without
// computing the sum (offsets and lengths come from the file: they can wrap).
constexpr bool rangeFits(std::uint64_t offset, std::uint64_t length, std::uint64_t size) noexcept {
  return offset <= size && length <= size - offset;
}

// CRC-32 as zlib and the MCAP spec define it (IEEE 802.3, reflected,
// polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF). Chain calls by
// passing the previous result as `crc`.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) noexcept;

std::vector<std::uint8_t> compress(Compression compression, std::span<const std::uint8_t> raw, int zstd_level);
// Throws LogError (naming `where`) when the data does not decompress to exactly `size` bytes.
std::vector<std::uint8_t> decompress(Compression compression, std::span<const std::uint8_t> packed, std::uint64_t size,
                                     const std::string& where);

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  template <class T>
  void put(T value) {
    const auto at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, &value, sizeof(T));
  }
  void bytes(std::span<const std::uint8_t> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  void string(std::string_view s) {
    put(static_cast<std::uint32_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
  }
  void stringMap(const std::map<std::string, std::string>& m);
  void idMap(const std::map<std::uint16_t, std::uint64_t>& m);
  // Starts a record; finish it with endRecord(returned position).
  std::size_t beginRecord(Opcode op) {
    put(static_cast<std::uint8_t>(op));
    put(std::uint64_t{0});
    return out_.size();
  }
  void endRecord(std::size_t body_start) {
    const std::uint64_t length = out_.size() - body_start;
    std::memcpy(out_.data() + body_start - 8, &length, 8);
  }

 private:
  std::vector<std::uint8_t>& out_;
};

// Reads a bounded byte range; every read past the end throws LogError
// naming `what` (the file and the record's offset).
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::span<const std::uint8_t> bytes(std::uint64_t n) {
    need(n);
    auto s = bytes_.subspan(at_, n);
    at_ += n;
    return s;
  }
  std::string string() {
    const auto n = get<std::uint32_t>();
    const auto s = bytes(n);
    return {s.begin(), s.end()};
  }
  std::map<std::string, std::string> stringMap();
  std::map<std::uint16_t, std::uint64_t> idMap();
  std::span<const std::uint8_t> rest() { return bytes(bytes_.size() - at_); }
  std::size_t position() const noexcept { return at_; }
  std::size_t remaining() const noexcept { return bytes_.size() - at_; }
  [[noreturn]] void fail(const std::string& why) const;

 private:
  void need(std::uint64_t n) const {
    if (n > bytes_.size() - at_) fail("record ends early");
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
  std::string what_;
};

// Appends one whole record (prefix included).
void writeSchema(ByteWriter& w, const Schema& s);
void writeChannel(ByteWriter& w, const Channel& c);
void writeMessage(ByteWriter& w, const Message& m);
void writeChunkIndex(ByteWriter& w, const ChunkIndex& c);
void writeStatistics(ByteWriter& w, const Statistics& s);
void writeMetadata(ByteWriter& w, const Metadata& m);

// Parse a record body (after the 9-byte prefix).
Schema readSchema(ByteReader& r);
Channel readChannel(ByteReader& r);
Message readMessage(ByteReader& r);
ChunkIndex readChunkIndex(ByteReader& r);
Statistics readStatistics(ByteReader& r);
Metadata readMetadata(ByteReader& r);

// A Chunk record body: its header fields and a view of the packed records.
struct ChunkBody {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  Compression compression = Compression::none;
  std::span<const std::uint8_t> records;
};
ChunkBody readChunkBody(ByteReader& r);
// Decompresses, checks the CRC and parses the records of a chunk; schemas and
// channels found inside go to the out-vectors. Throws LogError naming `where`.
std::vector<Message> unpackChunk(const ChunkBody& chunk, const std::string& where,
                                 std::vector<Schema>* schemas = nullptr, std::vector<Channel>* channels = nullptr);

}  // namespace tslam::hal::log::detail
