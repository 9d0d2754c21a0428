#include "tslam/hal/ros2/cdr.hpp"

#include <bit>
#include <cstdint>

namespace tslam::hal::ros2 {

namespace {
constexpr std::size_t kHeaderBytes = 4;
}

CdrReader::CdrReader(std::span<const std::uint8_t> message) : bytes_(message) {
  if (bytes_.size() < kHeaderBytes)
    throw CdrError("CDR message of " + std::to_string(bytes_.size()) + " bytes: shorter than its 4-byte header");
  // Representation identifier (big-endian uint16): 0 CDR_BE, 1 CDR_LE; the
  // others are XCDR2 or parameter lists, which rmw's default does not write.
  const unsigned id = (unsigned{bytes_[0]} << 8) | bytes_[1];
  if (id > 1)
    throw CdrError("CDR encapsulation 0x" + std::to_string(bytes_[0]) + "/" + std::to_string(bytes_[1]) +
                   " is not plain CDR (only CDR_BE 0x0000 and CDR_LE 0x0001 are read)");
  little_endian_ = id == 1;
}

void CdrReader::fail(const std::string& field, const std::string& what) const {
  throw CdrError("CDR field '" + field + "' at byte " + std::to_string(at_) + ": " + what);
}

void CdrReader::align(std::size_t size, const char* field) {
  const std::size_t from_origin = at_ - kHeaderBytes;
  const std::size_t pad = (size - from_origin % size) % size;
  need(pad, field);
  at_ += pad;
}

void CdrReader::need(std::size_t size, const char* field) const {
  if (size > remaining())
    fail(field, "needs " + std::to_string(size) + " bytes, " + std::to_string(remaining()) +
                    " left (message truncated or of another type)");
}

std::string CdrReader::readString(const char* field) {
  const auto length = read<std::uint32_t>(field);
  need(length, field);
  const char* begin = reinterpret_cast<const char*>(bytes_.data() + at_);
  at_ += length;
  // The length counts the NUL; a writer that leaves it out is tolerated.
  std::size_t size = length;
  if (size > 0 && begin[size - 1] == '\0') --size;
  return std::string(begin, size);
}

std::uint32_t CdrReader::readSequenceLength(const char* field, std::size_t min_element_bytes) {
  const auto n = read<std::uint32_t>(field);
  if (min_element_bytes > 0 && n > remaining() / min_element_bytes)
    fail(field, "sequence of " + std::to_string(n) + " elements does not fit in the " + std::to_string(remaining()) +
                    " bytes left");
  return n;
}

std::span<const std::uint8_t> CdrReader::readByteSequence(const char* field) {
  const std::uint32_t n = readSequenceLength(field, 1);
  const auto view = bytes_.subspan(at_, n);
  at_ += n;
  return view;
}

static_assert(std::endian::native == std::endian::little, "CdrWriter writes CDR_LE by copying host values");

CdrWriter::CdrWriter() : bytes_{0x00, 0x01, 0x00, 0x00} {}

void CdrWriter::align(std::size_t size) {
  const std::size_t from_origin = bytes_.size() - kHeaderBytes;
  bytes_.resize(bytes_.size() + (size - from_origin % size) % size, 0);
}

void CdrWriter::writeString(const std::string& value) {
  write<std::uint32_t>(static_cast<std::uint32_t>(value.size() + 1));
  bytes_.insert(bytes_.end(), value.begin(), value.end());
  bytes_.push_back(0);
}

void CdrWriter::writeSequenceLength(std::size_t n) {
  if (n > UINT32_MAX) throw CdrError("CDR sequence of " + std::to_string(n) + " elements: more than 2^32 - 1");
  write<std::uint32_t>(static_cast<std::uint32_t>(n));
}

void CdrWriter::writeByteSequence(std::span<const std::uint8_t> bytes) {
  writeSequenceLength(bytes.size());
  bytes_.insert(bytes_.end(), bytes.begin(), bytes.end());
}

}  // namespace tslam::hal::ros2
