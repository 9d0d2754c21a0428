#include "tslam/hal/device.hpp"

namespace tslam::hal {

const char* toString(HealthState state) noexcept {
  switch (state) {
    case HealthState::ok: return "ok";
    case HealthState::stale: return "stale";
    case HealthState::disconnected: return "disconnected";
  }
  return "unknown";
}

}  // namespace tslam::hal
