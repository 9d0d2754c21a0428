#include "tslam/hal/devices/frame_pairing.hpp"

namespace tslam::hal::devices {

template <class Mine, class Theirs>
std::optional<Theirs> FramePairing::match(Mine& image, std::deque<Mine>& mine, std::deque<Theirs>& theirs) {
  // Their frames older than this one by more than the tolerance can pair
  // with nothing of ours any more: ours arrive in time order.
  while (!theirs.empty() && theirs.front().stamp < image.stamp - tolerance_) {
    theirs.pop_front();
    ++unpaired_;
  }
  std::optional<std::size_t> best;
  Duration best_gap = tolerance_;
  for (std::size_t i = 0; i < theirs.size(); ++i) {
    const Duration gap = theirs[i].stamp > image.stamp ? theirs[i].stamp - image.stamp : image.stamp - theirs[i].stamp;
    if (gap <= best_gap) {
      best = i;
      best_gap = gap;
    }
  }
  if (best) {
    Theirs partner = std::move(theirs[*best]);
    unpaired_ += *best;  // older ones skipped over
    theirs.erase(theirs.begin(), theirs.begin() + static_cast<std::ptrdiff_t>(*best + 1));
    return partner;
  }
  mine.push_back(std::move(image));
  if (mine.size() > max_waiting_) {
    mine.pop_front();
    ++unpaired_;
  }
  return std::nullopt;
}

std::optional<DepthColourPair> FramePairing::addDepth(DepthImage image) {
  if (std::optional<ColourImage> colour = match(image, depth_, colour_))
    return DepthColourPair{std::move(image), std::move(*colour)};
  return std::nullopt;
}

std::optional<DepthColourPair> FramePairing::addColour(ColourImage image) {
  if (std::optional<DepthImage> depth = match(image, colour_, depth_))
    return DepthColourPair{std::move(*depth), std::move(image)};
  return std::nullopt;
}

}  // namespace tslam::hal::devices
