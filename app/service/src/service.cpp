#include "tslam/app/service.hpp"

#include <algorithm>
#include <ostream>

#include "tslam/app/status_blink.hpp"

namespace tslam::app::service {

namespace {

constexpr auto kLedUpdatePeriod = std::chrono::milliseconds(100);

std::chrono::milliseconds millis(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

}  // namespace

hal::HealthState worstHealth(const std::vector<hal::StreamHealth>& health) {
  hal::HealthState worst = hal::HealthState::ok;
  for (const auto& s : health) worst = std::max(worst, s.health.state);
  return worst;
}

OnboardService::OnboardService(ServiceConfig config, SdNotifier notifier, std::unique_ptr<hal::devices::GpioChip> chip,
                               std::optional<std::chrono::microseconds> watchdog_period)
    : config_(std::move(config)),
      notifier_(std::move(notifier)),
      chip_(std::move(chip)),
      watchdog_period_(watchdog_period) {}

OnboardService OnboardService::fromEnvironment(const ServiceConfig& config, std::ostream& warnings) {
  std::unique_ptr<hal::devices::GpioChip> chip;
  if (!config.status_led_chip.empty()) {
    try {
      chip = hal::devices::openGpiodChip(config.status_led_chip);
    } catch (const hal::DeviceError& e) {
      warnings << "warning: no status LED: " << e.what() << "\n";
    }
  }
  return OnboardService(config, SdNotifier::fromEnvironment(), std::move(chip), watchdogPeriodFromEnvironment());
}

SelfTestReport OnboardService::selfTest(const Config& config, const hal::MessageSource* devices, std::ostream& out) {
  SelfTestReport report = runSelfTest(config, devices);
  out << formatSelfTest(report) << std::flush;
  try {
    writeSelfTest(std::filesystem::path(config.run.out_dir) / "self_test.json", report);
  } catch (const std::exception& e) {
    out << "warning: " << e.what() << "\n";
  }
  const CheckResult* failure = report.firstFailure();
  if (!failure) return report;
  notifier_.send("STATUS=self-test failed: " + failure->name + ": " + failure->detail);
  if (chip_) {
    const auto line = chip_->requestOutput(static_cast<unsigned>(config_.status_led_line), false, "tunnelslam-status");
    showBlinkCode(*line, failure->blink_code, millis(config_.failure_blink_s));
    line->set(false);
  }
  return report;
}

void OnboardService::started(const std::string& status) {
  if (chip_ && !led_) led_ = std::make_unique<hal::devices::StatusLed>(*chip_, config_.status_led_line);
  notifier_.ready(status);
  if (watchdog_period_ && notifier_.enabled() && !pinger_)
    pinger_ = std::make_unique<WatchdogPinger>(notifier_, *watchdog_period_);
}

void OnboardService::heartbeat(const hal::MessageSource* devices) {
  if (pinger_) pinger_->beat();
  if (!led_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_led_update_) return;
  next_led_update_ = now + kLedUpdatePeriod;
  led_->show(devices ? worstHealth(devices->health()) : hal::HealthState::ok, hal::SensorClock::now());
}

void OnboardService::stopping(const std::string& status) {
  if (stopping_sent_) return;
  stopping_sent_ = true;
  pinger_.reset();  // systemd's stop timeout (TimeoutStopSec) bounds the rest
  notifier_.stopping(status);
}

}  // namespace tslam::app::service
