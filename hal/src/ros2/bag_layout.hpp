#pragma once
// Which topics of a bag are read, and the sensors' mounting from /tf_static.
#include "tslam/hal/ros2/bag_source.hpp"

namespace tslam::hal::ros2::detail {

BagLayout readLayout(const log::McapReader& reader, const BagConfig& config);

}  // namespace tslam::hal::ros2::detail
