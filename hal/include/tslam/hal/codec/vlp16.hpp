#pragma once
// Velodyne VLP-16 data packets (single return mode), as documented in the
// VLP-16 user manual: 1206 bytes = 12 data blocks of 100 bytes
//   [0xFF 0xEE][azimuth uint16 LE, 0.01 deg][2 firing sequences x 16 lasers x
//   (distance uint16 LE, 2 mm units; reflectivity uint8)]
// followed by a uint32 LE timestamp (microseconds past the hour of the first
// firing), a return-mode byte (0x37 strongest, 0x38 last) and a product byte
// (0x22 = VLP-16). A firing sequence lasts 55.296 us, lasers fire 2.304 us
// apart. Sensor frame: y at azimuth 0, azimuth clockwise seen from above
// (towards +x), z up: x = d cos(w) sin(a), y = d cos(w) cos(a), z = d sin(w).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "tslam/hal/codec/decode_result.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::hal::codec::vlp16 {

constexpr std::size_t kPacketBytes = 1206;
constexpr std::size_t kBlocksPerPacket = 12;
constexpr std::size_t kSequencesPerPacket = 24;
constexpr std::size_t kLasers = 16;
constexpr double kSequenceSeconds = 55.296e-6;
constexpr double kLaserSeconds = 2.304e-6;
constexpr double kDistanceUnitM = 0.002;
constexpr std::uint8_t kReturnStrongest = 0x37;
constexpr std::uint8_t kReturnLast = 0x38;
constexpr std::uint8_t kProductVlp16 = 0x22;

// Elevation of laser id 0..15 (firing order), degrees.
double laserElevationDeg(std::size_t laser) noexcept;
// Ring 0 (lowest, -15 deg) .. 15 (highest) of a laser id.
std::uint16_t laserRing(std::size_t laser) noexcept;

// One laser's return, quantised as on the wire.
struct RawReturn {
  std::uint16_t distance_2mm = 0;  // 0: no return
  std::uint8_t reflectivity = 0;
};

// What the packet holds, in wire units.
struct PacketFields {
  std::array<std::uint16_t, kBlocksPerPacket> azimuth_cdeg{};  // 0..35999
  std::array<std::array<RawReturn, kLasers>, kSequencesPerPacket> returns{};
  std::uint32_t timestamp_us = 0;  // past the hour
  std::uint8_t return_mode = kReturnStrongest;
  std::uint8_t product = kProductVlp16;
};

std::vector<std::uint8_t> encodePacket(const PacketFields& fields);
// Checks length, block flags, azimuth range, product id.
Decoded<PacketFields> decodePacket(std::span<const std::uint8_t> bytes);

// Azimuth (degrees) of laser `laser` in sequence `sequence` of a packet,
// interpolated between block azimuths as the manual describes.
double firingAzimuthDeg(const PacketFields& fields, std::size_t sequence, std::size_t laser) noexcept;
// Time of that firing after the packet's first firing, seconds.
double firingOffsetSeconds(std::size_t sequence, std::size_t laser) noexcept;
// The Cartesian point of a return (sensor frame).
LidarPoint toPoint(std::uint16_t distance_2mm, std::uint8_t reflectivity, std::size_t laser, double azimuth_deg);

// Assembles decoded packets into full rotations, cut where the azimuth wraps
// past `cut_azimuth_deg`. Point times are relative to the scan stamp (its
// first point); a packet's firings are timed from LidarPacket::stamp (= the
// first firing of the packet).
class ScanAssembler {
 public:
  explicit ScanAssembler(double cut_azimuth_deg = 0.0) : cut_deg_(cut_azimuth_deg) {}
  // Adds a packet; returns a completed scan when this packet closed one.
  // Undecodable packets are counted and ignored (decodeErrors()).
  std::optional<LidarScan> add(const LidarPacket& packet);
  // Stamp of the first point of the scan being assembled, if any.
  std::optional<Time> pendingStamp() const;
  std::uint64_t decodeErrors() const noexcept { return decode_errors_; }
  const std::string& lastError() const noexcept { return last_error_; }

 private:
  double cut_deg_;
  LidarScan current_;
  bool has_points_ = false;
  std::optional<double> last_azimuth_deg_;
  std::uint64_t decode_errors_ = 0;
  std::string last_error_;
};

}  // namespace tslam::hal::codec::vlp16
