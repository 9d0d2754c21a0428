#include "tslam/hal/time.hpp"

#include <ctime>

namespace tslam::hal {

SensorClock::time_point SensorClock::now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return time_point{duration{static_cast<rep>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec}};
}

}  // namespace tslam::hal
