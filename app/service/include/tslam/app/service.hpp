#pragma once
// tunnelslam as the robot's onboard service (`run --service`): the
// self-test at start-up and its outcome on the status LED, READY/STOPPING
// to systemd, and the watchdog pinged only while the survey loop makes
// progress. docs/deployment.md describes the behaviour.
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "tslam/app/config.hpp"
#include "tslam/app/sd_notify.hpp"
#include "tslam/app/self_test.hpp"
#include "tslam/hal/devices/gpio.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::app::service {

class OnboardService {
 public:
  // `chip` drives the status LED (nullptr: no LED); `watchdog_period`
  // comes from systemd ($WATCHDOG_USEC), nullopt: no watchdog.
  OnboardService(ServiceConfig config, SdNotifier notifier, std::unique_ptr<hal::devices::GpioChip> chip,
                 std::optional<std::chrono::microseconds> watchdog_period);
  // From the environment and service config; a status LED chip that cannot be opened is a warning.
  static OnboardService fromEnvironment(const ServiceConfig& config, std::ostream& warnings);

  // Runs the self-test, prints it to `out`, writes self_test.json to
  // `out_dir`. On failure: STATUS to systemd and the blink code on the LED
  // for failure_blink_s (the caller then exits with an error).
  SelfTestReport selfTest(const Config& config, const hal::MessageSource* devices, std::ostream& out);
  // READY=1 and the watchdog pinger started; the LED steady on.
  void started(const std::string& status);
  // For every processed message: a watchdog heartbeat, and the LED shows
  // the worst health of `devices` (if any) a few times per second.
  void heartbeat(const hal::MessageSource* devices);
  // STOPPING=1 (once).
  void stopping(const std::string& status);
  std::uint64_t watchdogPings() const noexcept { return pinger_ ? pinger_->pings() : 0; }

 private:
  ServiceConfig config_;
  SdNotifier notifier_;
  std::unique_ptr<hal::devices::GpioChip> chip_;
  std::optional<std::chrono::microseconds> watchdog_period_;
  std::unique_ptr<WatchdogPinger> pinger_;
  std::unique_ptr<hal::devices::StatusLed> led_;
  std::chrono::steady_clock::time_point next_led_update_{};
  bool stopping_sent_ = false;
};

// The worst state over every stream (ok when there are none).
hal::HealthState worstHealth(const std::vector<hal::StreamHealth>& health);

}  // namespace tslam::app::service
