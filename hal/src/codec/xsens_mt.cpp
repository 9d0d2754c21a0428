#include "tslam/hal/codec/xsens_mt.hpp"

#include <bit>
#include <cstring>
#include <string>

namespace tslam::hal::codec::xsens {

namespace {

constexpr std::uint8_t kExtendedLength = 0xFF;
constexpr std::size_t kMaxDataBytes = 2048;  // far above any MTData2 configuration

void putU16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
}

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>((v >> shift) & 0xFF));
}

std::uint32_t getU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) << 24 | static_cast<std::uint32_t>(p[1]) << 16 |
         static_cast<std::uint32_t>(p[2]) << 8 | static_cast<std::uint32_t>(p[3]);
}

void putVector(std::vector<std::uint8_t>& out, std::uint16_t xdi, const Eigen::Vector3f& v) {
  putU16(out, xdi);
  out.push_back(12);
  for (int i = 0; i < 3; ++i) putU32(out, std::bit_cast<std::uint32_t>(v[i]));
}

Eigen::Vector3f getVector(const std::uint8_t* p) {
  Eigen::Vector3f v;
  for (int i = 0; i < 3; ++i) v[i] = std::bit_cast<float>(getU32(p + 4 * i));
  return v;
}

std::string hex16(std::uint16_t v) {
  static const char* digits = "0123456789ABCDEF";
  std::string s = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) s += digits[(v >> shift) & 0xF];
  return s;
}

// Checks the payload size of a known XDI; "" when fine or unknown.
std::string sizeProblem(std::uint16_t xdi, std::size_t size) {
  std::size_t expected = 0;
  switch (xdi) {
    case kXdiPacketCounter: expected = 2; break;
    case kXdiSampleTimeFine: expected = 4; break;
    case kXdiAcceleration:
    case kXdiRateOfTurn: expected = 12; break;
    default: return "";
  }
  if (size == expected) return "";
  return "MTData2 XDI " + hex16(xdi) + ": size " + std::to_string(size) + ", expected " + std::to_string(expected);
}

}  // namespace

std::vector<std::uint8_t> encodeMessage(const XbusMessage& message) {
  std::vector<std::uint8_t> out{kPreamble, kBusId, message.mid};
  if (message.data.size() < kExtendedLength) {
    out.push_back(static_cast<std::uint8_t>(message.data.size()));
  } else {
    out.push_back(kExtendedLength);
    putU16(out, static_cast<std::uint16_t>(message.data.size()));
  }
  out.insert(out.end(), message.data.begin(), message.data.end());
  std::uint8_t sum = 0;
  for (std::size_t i = 1; i < out.size(); ++i) sum = static_cast<std::uint8_t>(sum + out[i]);
  out.push_back(static_cast<std::uint8_t>(0x100 - sum));
  return out;
}

XbusMessage encodeMtData2(const MtData2Sample& s) {
  XbusMessage m{kMidMtData2, {}};
  if (s.packet_counter) {
    putU16(m.data, kXdiPacketCounter);
    m.data.push_back(2);
    putU16(m.data, *s.packet_counter);
  }
  if (s.sample_time_fine) {
    putU16(m.data, kXdiSampleTimeFine);
    m.data.push_back(4);
    putU32(m.data, *s.sample_time_fine);
  }
  if (s.acceleration_m_s2) putVector(m.data, kXdiAcceleration, *s.acceleration_m_s2);
  if (s.rate_of_turn_rad_s) putVector(m.data, kXdiRateOfTurn, *s.rate_of_turn_rad_s);
  return m;
}

Decoded<MtData2Sample> decodeMtData2(const XbusMessage& message) {
  using R = Decoded<MtData2Sample>;
  if (message.mid != kMidMtData2)
    return R::failure("Xbus MID " + std::to_string(message.mid) + " is not MTData2 (0x36)");
  MtData2Sample s;
  const std::vector<std::uint8_t>& d = message.data;
  std::size_t at = 0;
  while (at < d.size()) {
    if (at + 3 > d.size()) return R::failure("MTData2 truncated packet header at byte " + std::to_string(at));
    const auto xdi = static_cast<std::uint16_t>(d[at] << 8 | d[at + 1]);
    const std::size_t size = d[at + 2];
    const std::uint8_t* p = d.data() + at + 3;
    if (at + 3 + size > d.size())
      return R::failure("MTData2 XDI " + hex16(xdi) + ": payload of " + std::to_string(size) + " bytes truncated");
    if (std::string problem = sizeProblem(xdi, size); !problem.empty()) return R::failure(problem);
    switch (xdi) {
      case kXdiPacketCounter: s.packet_counter = static_cast<std::uint16_t>(p[0] << 8 | p[1]); break;
      case kXdiSampleTimeFine: s.sample_time_fine = getU32(p); break;
      case kXdiAcceleration: s.acceleration_m_s2 = getVector(p); break;
      case kXdiRateOfTurn: s.rate_of_turn_rad_s = getVector(p); break;
      default: break;  // data this decoder does not use
    }
    at += 3 + size;
  }
  return R::success(s);
}

void XbusFramer::feed(std::span<const std::uint8_t> bytes) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

std::optional<XbusMessage> XbusFramer::next() {
  for (;;) {
    while (!buffer_.empty() && buffer_.front() != kPreamble) {
      buffer_.pop_front();
      ++skipped_bytes_;
    }
    if (buffer_.size() < 4) return std::nullopt;
    if (buffer_[1] != kBusId) {  // a 0xFA inside garbage: not a message start
      buffer_.pop_front();
      ++skipped_bytes_;
      continue;
    }
    std::size_t header = 4;
    std::size_t length = buffer_[3];
    if (length == kExtendedLength) {
      if (buffer_.size() < 6) return std::nullopt;
      length = static_cast<std::size_t>(buffer_[4]) << 8 | buffer_[5];
      header = 6;
    }
    if (length > kMaxDataBytes) {
      buffer_.pop_front();
      ++skipped_bytes_;
      continue;
    }
    const std::size_t total = header + length + 1;
    if (buffer_.size() < total) return std::nullopt;
    std::uint8_t sum = 0;
    for (std::size_t i = 1; i < total; ++i) sum = static_cast<std::uint8_t>(sum + buffer_[i]);
    if (sum != 0) {  // corrupt: resynchronise on the next preamble after this one
      ++checksum_errors_;
      buffer_.pop_front();
      ++skipped_bytes_;
      continue;
    }
    XbusMessage m;
    m.mid = buffer_[2];
    m.data.assign(buffer_.begin() + static_cast<std::ptrdiff_t>(header),
                  buffer_.begin() + static_cast<std::ptrdiff_t>(header + length));
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(total));
    return m;
  }
}

}  // namespace tslam::hal::codec::xsens
