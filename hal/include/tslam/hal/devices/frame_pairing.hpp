#pragma once
// Pairs the frames of two free-running camera streams (a D4xx's depth and
// colour nodes) by timestamp: a frame pairs with the other stream's frame
// nearest in time within a tolerance. Frames that can no longer find a
// partner (the other stream has moved past them, or too many wait) are
// dropped and counted. Streams must each arrive in time order; either may lag
// the other by a few frames.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "tslam/hal/time.hpp"

namespace tslam::hal::devices {

struct DepthImage {
  Time stamp{};
  std::vector<std::uint16_t> depth;
};

struct ColourImage {
  Time stamp{};
  std::vector<std::uint8_t> rgb;
};

struct DepthColourPair {
  DepthImage depth;
  ColourImage colour;
};

class FramePairing {
 public:
  explicit FramePairing(Duration tolerance, std::size_t max_waiting = 4) : tolerance_(tolerance), max_waiting_(max_waiting) {}
  // Each returns the pair the frame completes, if any.
  std::optional<DepthColourPair> addDepth(DepthImage image);
  std::optional<DepthColourPair> addColour(ColourImage image);
  // Frames dropped without a partner, both streams.
  std::uint64_t unpaired() const noexcept { return unpaired_; }
  // Forget waiting frames (after a reconnect); they are not counted.
  void clear() noexcept {
    depth_.clear();
    colour_.clear();
  }

 private:
  template <class Mine, class Theirs>
  std::optional<Theirs> match(Mine& image, std::deque<Mine>& mine, std::deque<Theirs>& theirs);

  Duration tolerance_;
  std::size_t max_waiting_;
  std::deque<DepthImage> depth_;
  std::deque<ColourImage> colour_;
  std::uint64_t unpaired_ = 0;
};

}  // namespace tslam::hal::devices
