#pragma once
// A LIDAR-only sequence of scan files as a MessageSource: a KITTI odometry
// sequence (velodyne/*.bin, times.txt, calib.txt) or any folder of PLY, PCD
// or KITTI .bin scans in name order, each read by registration's cloud I/O
// (with per-point intensity, ring and time where the file has them).
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <vector>

#include "tslam/hal/source.hpp"

namespace tslam::app {

class SequenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ScanSequence {
  std::filesystem::path dir;
  std::vector<std::filesystem::path> scans;  // in name order
  std::vector<hal::Time> stamps;             // one per scan
};

// Seconds, one a line, non-decreasing; throws SequenceError naming file:line.
std::vector<double> readTimes(const std::filesystem::path& path);
// The "Tr:" line of a KITTI calib.txt: T_cam0_velo.
Eigen::Isometry3d readCalibTr(const std::filesystem::path& path);

// DIR/velodyne/*.bin with DIR/times.txt (one time per scan).
ScanSequence kittiScans(const std::filesystem::path& dir);
// DIR/*.{ply,pcd,bin} in name order; stamps from DIR/times.txt when present,
// else from the file names, which must then all be numbers: seconds
// ("1699999999.123.pcd"), or integer nanoseconds when above 1e14
// ("1699999999123456789.pcd"). Throws SequenceError otherwise.
ScanSequence folderScans(const std::filesystem::path& dir);

class ScanSequenceSource final : public hal::MessageSource {
 public:
  explicit ScanSequenceSource(ScanSequence sequence) : sequence_(std::move(sequence)) {}
  // Throws SequenceError naming the file when a scan cannot be read.
  std::optional<hal::SensorMessage> next() override;
  std::vector<hal::StreamHealth> health() const override;
  const ScanSequence& sequence() const noexcept { return sequence_; }

 private:
  ScanSequence sequence_;
  std::size_t next_ = 0;
  hal::Health health_{hal::HealthState::ok, {}, std::nullopt, 0, 0};
};

}  // namespace tslam::app
