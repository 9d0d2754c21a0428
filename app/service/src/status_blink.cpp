#include "tslam/app/status_blink.hpp"

#include <cmath>
#include <optional>
#include <thread>

namespace tslam::app::service {

double blinkCodePeriod(int code) { return code <= 0 ? 0.0 : code * (kFlashOnS + kFlashOffS) + kCodePauseS; }

bool blinkCodeLit(int code, double t_s) {
  if (code <= 0) return true;
  const double in_period = std::fmod(std::max(0.0, t_s), blinkCodePeriod(code));
  const double flashes_s = code * (kFlashOnS + kFlashOffS);
  if (in_period >= flashes_s) return false;  // the pause after the flashes
  return std::fmod(in_period, kFlashOnS + kFlashOffS) < kFlashOnS;
}

void showBlinkCode(hal::devices::GpioOutputLine& line, int code, std::chrono::milliseconds duration) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  std::optional<bool> lit;
  for (auto now = start; now - start < duration; now = Clock::now()) {
    const bool on = blinkCodeLit(code, std::chrono::duration<double>(now - start).count());
    if (lit != on) line.set(on);
    lit = on;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  if (code == 0 && lit != true) line.set(true);
}

}  // namespace tslam::app::service
