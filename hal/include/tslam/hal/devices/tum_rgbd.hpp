#pragma once
// RGB-D frames from a folder in the TUM RGB-D benchmark layout:
//   rgb.txt, depth.txt: "<timestamp seconds> <relative path>" per line, '#' comments
//   rgb/*.png: 8-bit colour; depth/*.png: 16-bit, depth_factor units per metre (5000)
// Colour and depth images are paired by nearest timestamp (each depth image
// used once, at most max_time_difference_s apart), in colour time order;
// colour frames without a partner are skipped. Stamps are the colour
// timestamps. Unreadable or inconsistent images are skipped and counted as
// garbage, the health reason naming the file.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/device.hpp"

namespace tslam::hal::devices {

struct TumRgbdConfig {
  std::filesystem::path folder;
  // Intrinsics of the sequence (defaults: TUM 'freiburg1' camera).
  double fx = 517.3, fy = 516.5, cx = 318.6, cy = 255.3;
  double depth_factor = 5000.0;  // depth units per metre
  double max_time_difference_s = 0.02;
  bool paced = false;  // deliver at the recording's rate instead of as fast as possible
};

struct TumFramePair {
  std::int64_t stamp_ns = 0;         // the colour image's timestamp
  std::filesystem::path rgb, depth;  // relative to the folder
};

// Reads and pairs rgb.txt and depth.txt; throws DeviceError naming file and line.
std::vector<TumFramePair> associateTumSequence(const TumRgbdConfig& config);

class TumRgbdSequence final : public RgbdCamera {
 public:
  explicit TumRgbdSequence(TumRgbdConfig config) : config_(std::move(config)) {}
  std::string name() const override { return "tum:" + config_.folder.string(); }
  void open() override;
  ReadResult<RgbdFrame> read(Duration timeout) override;
  Health health() const override;
  void close() override { opened_ = false; }
  std::size_t frameCount() const noexcept { return pairs_.size(); }

 private:
  std::optional<RgbdFrame> load(const TumFramePair& pair);

  TumRgbdConfig config_;
  std::vector<TumFramePair> pairs_;
  std::size_t next_ = 0;
  bool opened_ = false;
  std::optional<Time> wall_start_;
  std::string last_error_;
  std::uint64_t delivered_ = 0, garbage_ = 0;
  std::optional<Time> last_data_;
};

}  // namespace tslam::hal::devices
