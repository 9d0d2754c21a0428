#pragma once
// Reading the OMG CDR serialisation that ROS 2 uses for its messages (the
// rmw's "cdr" message encoding, XCDR version 1): a 4-byte encapsulation
// header (0x00 0x00 big-endian, 0x00 0x01 little-endian; options ignored),
// then every primitive aligned to its own size, counted from the end of the
// header; a string is a uint32 length that counts its terminating NUL, then
// the bytes; a sequence is a uint32 element count, then the elements.
// CdrReader is a pure reader over a byte span: every failure is a CdrError
// naming the field being read and the byte offset, never a read past the
// end. CdrWriter writes the same layout, little-endian, for the field log.
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace tslam::hal::ros2 {

class CdrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CdrReader {
 public:
  // Reads the encapsulation header; throws CdrError for a message too short
  // or an encapsulation other than plain CDR (XCDR2, parameter lists).
  explicit CdrReader(std::span<const std::uint8_t> message);

  bool littleEndian() const noexcept { return little_endian_; }
  std::size_t offset() const noexcept { return at_; }  // from the message's start (header included)
  std::size_t remaining() const noexcept { return bytes_.size() - at_; }

  template <typename T>
  T read(const char* field) {
    static_assert(std::is_arithmetic_v<T>);
    align(sizeof(T), field);
    need(sizeof(T), field);
    T value;
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, bytes_.data() + at_, sizeof(T));
    if (!little_endian_)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
    std::memcpy(&value, raw, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  bool readBool(const char* field) { return read<std::uint8_t>(field) != 0; }
  std::string readString(const char* field);
  // A sequence's element count, checked against what is left (each element at
  // least min_element_bytes), so a corrupt count cannot ask for gigabytes.
  std::uint32_t readSequenceLength(const char* field, std::size_t min_element_bytes);
  // uint8[] as a view into the message.
  std::span<const std::uint8_t> readByteSequence(const char* field);
  template <typename T>
  std::vector<T> readSequence(const char* field) {
    const std::uint32_t n = readSequenceLength(field, sizeof(T));
    std::vector<T> out;
    out.reserve(n);
    for (std::uint32_t i = 0; i < n; ++i) out.push_back(read<T>(field));
    return out;
  }
  template <typename T, std::size_t N>
  void readArray(const char* field, T (&out)[N]) {
    for (std::size_t i = 0; i < N; ++i) out[i] = read<T>(field);
  }

  [[noreturn]] void fail(const std::string& field, const std::string& what) const;

 private:
  void align(std::size_t size, const char* field);
  void need(std::size_t size, const char* field) const;

  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 4;  // after the encapsulation header; alignment counts from here
  bool little_endian_ = true;
};

class CdrWriter {
 public:
  CdrWriter();  // the CDR_LE encapsulation header

  template <typename T>
  void write(T value) {
    static_assert(std::is_arithmetic_v<T>);
    align(sizeof(T));
    const auto at = bytes_.size();
    bytes_.resize(at + sizeof(T));
    std::memcpy(bytes_.data() + at, &value, sizeof(T));  // the hosts we build for are little-endian
  }
  void writeBool(bool value) { write<std::uint8_t>(value ? 1 : 0); }
  void writeString(const std::string& value);
  void writeSequenceLength(std::size_t n);
  void writeByteSequence(std::span<const std::uint8_t> bytes);
  template <typename T>
  void writeSequence(std::span<const T> values) {
    writeSequenceLength(values.size());
    for (const T& v : values) write<T>(v);
  }
  template <typename T, std::size_t N>
  void writeArray(const T (&values)[N]) {
    for (const T& v : values) write<T>(v);
  }

  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  void align(std::size_t size);
  std::vector<std::uint8_t> bytes_;
};

}  // namespace tslam::hal::ros2
