#pragma once
// An RGB-D camera published as separate topics (a colour Image, a depth Image
// registered to it, the colour CameraInfo: realsense2_camera's
// color/image_raw, aligned_depth_to_color/image_raw, color/camera_info)
// paired into RgbdFrames: a colour and a depth image with the same header
// stamp make one frame, with the latest CameraInfo. Images that find no
// partner among the last few of the other stream are dropped and counted.
#include <cstddef>
#include <deque>
#include <optional>

#include "tslam/hal/ros2/ros2_messages.hpp"

namespace tslam::hal::ros2 {

class CameraPairing {
 public:
  // Each returns the frame the message completes, if any; throws CdrError
  // when the pair does not fit (toRgbdFrame).
  std::optional<RgbdFrame> addColour(ImageMsg image);
  std::optional<RgbdFrame> addDepth(ImageMsg image);
  void addInfo(CameraInfoMsg info) { info_ = std::move(info); }

  std::size_t unpaired() const noexcept { return unpaired_; }

 private:
  std::optional<RgbdFrame> pair(ImageMsg image, std::deque<ImageMsg>& mine, std::deque<ImageMsg>& theirs,
                                bool image_is_colour);

  static constexpr std::size_t kWaiting = 4;  // images kept per stream while their partner is due
  std::optional<CameraInfoMsg> info_;
  std::deque<ImageMsg> colour_, depth_;
  std::size_t unpaired_ = 0;
};

}  // namespace tslam::hal::ros2
