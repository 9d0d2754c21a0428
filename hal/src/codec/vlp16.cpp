#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/geometry/rotation.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace tslam::hal::codec::vlp16 {

namespace {

constexpr std::array<double, kLasers> kElevationDeg{-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
constexpr std::size_t kBlockBytes = 100;
constexpr std::uint8_t kFlag0 = 0xFF;
constexpr std::uint8_t kFlag1 = 0xEE;
constexpr std::uint16_t kAzimuthLimit = 36000;

void putU16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}

std::uint16_t getU16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}

using geometry::degToRad;

// Azimuth advance (degrees) from block b to the next, unwrapped; the last
// block reuses the previous advance.
double blockAdvanceDeg(const PacketFields& f, std::size_t block) {
  const std::size_t a = block + 1 < kBlocksPerPacket ? block : block - 1;
  double d = (f.azimuth_cdeg[a + 1] - f.azimuth_cdeg[a]) / 100.0;
  if (d < 0) d += 360.0;
  return d;
}

}  // namespace

double laserElevationDeg(std::size_t laser) noexcept { return kElevationDeg[laser % kLasers]; }

std::uint16_t laserRing(std::size_t laser) noexcept {
  return static_cast<std::uint16_t>(laser % 2 == 0 ? laser / 2 : laser / 2 + 8);
}

std::vector<std::uint8_t> encodePacket(const PacketFields& f) {
  std::vector<std::uint8_t> out;
  out.reserve(kPacketBytes);
  for (std::size_t b = 0; b < kBlocksPerPacket; ++b) {
    out.push_back(kFlag0);
    out.push_back(kFlag1);
    putU16(out, f.azimuth_cdeg[b]);
    for (std::size_t s = 2 * b; s < 2 * b + 2; ++s)
      for (const RawReturn& r : f.returns[s]) {
        putU16(out, r.distance_2mm);
        out.push_back(r.reflectivity);
      }
  }
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>((f.timestamp_us >> (8 * i)) & 0xFF));
  out.push_back(f.return_mode);
  out.push_back(f.product);
  return out;
}

Decoded<PacketFields> decodePacket(std::span<const std::uint8_t> bytes) {
  using R = Decoded<PacketFields>;
  if (bytes.size() != kPacketBytes)
    return R::failure("VLP-16 packet of " + std::to_string(bytes.size()) + " bytes, expected 1206");
  PacketFields f;
  for (std::size_t b = 0; b < kBlocksPerPacket; ++b) {
    const std::size_t at = b * kBlockBytes;
    if (bytes[at] != kFlag0 || bytes[at + 1] != kFlag1)
      return R::failure("VLP-16 block " + std::to_string(b) + ": flag is not 0xFFEE");
    f.azimuth_cdeg[b] = getU16(bytes, at + 2);
    if (f.azimuth_cdeg[b] >= kAzimuthLimit)
      return R::failure("VLP-16 block " + std::to_string(b) + ": azimuth " + std::to_string(f.azimuth_cdeg[b]) +
                        " out of 0..35999");
    for (std::size_t k = 0; k < 2 * kLasers; ++k) {
      const std::size_t p = at + 4 + 3 * k;
      f.returns[2 * b + k / kLasers][k % kLasers] = RawReturn{getU16(bytes, p), bytes[p + 2]};
    }
  }
  const std::size_t tail = kBlocksPerPacket * kBlockBytes;
  f.timestamp_us = static_cast<std::uint32_t>(bytes[tail]) | static_cast<std::uint32_t>(bytes[tail + 1]) << 8 |
                   static_cast<std::uint32_t>(bytes[tail + 2]) << 16 |
                   static_cast<std::uint32_t>(bytes[tail + 3]) << 24;
  f.return_mode = bytes[tail + 4];
  f.product = bytes[tail + 5];
  if (f.product != kProductVlp16) return R::failure("VLP-16 packet: product id " + std::to_string(f.product));
  if (f.return_mode != kReturnStrongest && f.return_mode != kReturnLast)
    return R::failure("VLP-16 packet: unsupported return mode " + std::to_string(f.return_mode));
  return R::success(f);
}

double firingOffsetSeconds(std::size_t sequence, std::size_t laser) noexcept {
  return static_cast<double>(sequence) * kSequenceSeconds + static_cast<double>(laser) * kLaserSeconds;
}

double firingAzimuthDeg(const PacketFields& f, std::size_t sequence, std::size_t laser) noexcept {
  const std::size_t block = sequence / 2;
  const double per_sequence = blockAdvanceDeg(f, block) / 2.0;
  const double fraction =
      static_cast<double>(sequence % 2) + static_cast<double>(laser) * kLaserSeconds / kSequenceSeconds;
  const double az = f.azimuth_cdeg[block] / 100.0 + per_sequence * fraction;
  return az >= 360.0 ? az - 360.0 : az;
}

LidarPoint toPoint(std::uint16_t distance_2mm, std::uint8_t reflectivity, std::size_t laser, double azimuth_deg) {
  const double d = distance_2mm * kDistanceUnitM;
  const double w = degToRad(laserElevationDeg(laser));
  const double a = degToRad(azimuth_deg);
  LidarPoint p;
  p.x = static_cast<float>(d * std::cos(w) * std::sin(a));
  p.y = static_cast<float>(d * std::cos(w) * std::cos(a));
  p.z = static_cast<float>(d * std::sin(w));
  p.intensity = static_cast<float>(reflectivity);
  p.ring = laserRing(laser);
  return p;
}

std::optional<Time> ScanAssembler::pendingStamp() const {
  if (!has_points_) return std::nullopt;
  return current_.stamp;
}

std::optional<LidarScan> ScanAssembler::add(const LidarPacket& packet) {
  const Decoded<PacketFields> fields = decodePacket(packet.bytes);
  if (!fields) {
    ++decode_errors_;
    last_error_ = fields.error();
    return std::nullopt;
  }
  std::optional<LidarScan> done;
  for (std::size_t s = 0; s < kSequencesPerPacket; ++s) {
    // The cut is decided per firing sequence, on its first laser's azimuth.
    const double az = firingAzimuthDeg(*fields, s, 0);
    const double rel = std::fmod(az - cut_deg_ + 360.0, 360.0);
    if (last_azimuth_deg_ && rel < *last_azimuth_deg_ && has_points_) {
      done = std::move(current_);
      current_ = LidarScan{};
      has_points_ = false;
    }
    last_azimuth_deg_ = rel;
    for (std::size_t l = 0; l < kLasers; ++l) {
      const RawReturn& r = fields->returns[s][l];
      if (r.distance_2mm == 0) continue;
      const Time t = packet.stamp + fromSeconds(firingOffsetSeconds(s, l));
      if (!has_points_) {
        current_.stamp = t;
        has_points_ = true;
      }
      LidarPoint p = toPoint(r.distance_2mm, r.reflectivity, l, firingAzimuthDeg(*fields, s, l));
      p.time_offset_s = static_cast<float>(toSeconds(t - current_.stamp));
      current_.points.push_back(p);
    }
  }
  return done;
}

}  // namespace tslam::hal::codec::vlp16
