#pragma once
// The JSON fields every JSON channel of the field log shares (the sensor
// messages' and the viewer channels'): a stamp {"sec", "nsec"} and a vector
// {"x", "y", "z"}.
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "tslam/hal/time.hpp"

namespace tslam::hal::log::detail {

inline nlohmann::json stampJson(Time t) {
  const SecondsNanoseconds s = splitSeconds(t);
  return {{"sec", s.sec}, {"nsec", s.nsec}};
}

inline nlohmann::json vec3Json(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }

}  // namespace tslam::hal::log::detail
