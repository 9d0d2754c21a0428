// libFuzzer: a ROS 2 bag (MCAP) through BagSource: the layout reader
// (bag_layout.cpp: topics by type, the first messages' frames, /tf_static),
// then every message through the CDR decoders, camera pairing and the reorder
// window. It may only refuse with BagError or LogError; what it serves is
// consumed to the end.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "tslam/hal/ros2/bag_source.hpp"

namespace ros2 = tslam::hal::ros2;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = tslam::fuzz::writeScratch("bag.mcap", data, size);
  try {
    ros2::BagSource bag(path);
    ros2::describeLayout(bag.layout());
    while (bag.next()) {
    }
    bag.health();
  } catch (const ros2::BagError&) {
  } catch (const tslam::hal::log::LogError&) {
  }
  return 0;
}
