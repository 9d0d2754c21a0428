#pragma once
// Blink codes on the status LED for the self-test's outcome: code N is N
// flashes (0.25 s on, 0.25 s off) followed by 1.5 s dark, repeated; code 0
// (passed) is steady on. During a survey the LED then shows the devices'
// health instead (hal::devices::StatusLed: steady, 1 Hz, 4 Hz).
#include <chrono>

#include "tslam/hal/devices/gpio.hpp"

namespace tslam::app::service {

constexpr double kFlashOnS = 0.25, kFlashOffS = 0.25, kCodePauseS = 1.5;

// One repetition of code N, in seconds (0 for code 0: no repetition).
double blinkCodePeriod(int code);
// Whether the LED is lit `t_s` seconds into showing `code`.
bool blinkCodeLit(int code, double t_s);
// Drives `line` with `code` for `duration` (wall time, the calling thread),
// writing the line only when its state changes.
void showBlinkCode(hal::devices::GpioOutputLine& line, int code, std::chrono::milliseconds duration);

}  // namespace tslam::app::service
