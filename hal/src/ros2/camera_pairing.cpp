#include "tslam/hal/ros2/camera_pairing.hpp"

#include <algorithm>

namespace tslam::hal::ros2 {

std::optional<RgbdFrame> CameraPairing::addColour(ImageMsg image) {
  return pair(std::move(image), colour_, depth_, true);
}

std::optional<RgbdFrame> CameraPairing::addDepth(ImageMsg image) {
  return pair(std::move(image), depth_, colour_, false);
}

std::optional<RgbdFrame> CameraPairing::pair(ImageMsg image, std::deque<ImageMsg>& mine, std::deque<ImageMsg>& theirs,
                                             bool image_is_colour) {
  const auto partner = std::find_if(theirs.begin(), theirs.end(),
                                    [&](const ImageMsg& m) { return m.header.stamp == image.header.stamp; });
  if (partner == theirs.end() || !info_) {
    mine.push_back(std::move(image));
    if (mine.size() > kWaiting) {
      mine.pop_front();
      ++unpaired_;
    }
    return std::nullopt;
  }
  const ImageMsg other = std::move(*partner);
  unpaired_ += static_cast<std::size_t>(partner - theirs.begin());  // older ones will never pair now
  theirs.erase(theirs.begin(), partner + 1);
  return image_is_colour ? toRgbdFrame(*info_, image, other) : toRgbdFrame(*info_, other, image);
}

}  // namespace tslam::hal::ros2
