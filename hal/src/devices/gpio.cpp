#include "tslam/hal/devices/gpio.hpp"

#include <cmath>

namespace tslam::hal::devices {

RadiationPulseCounter::RadiationPulseCounter(GpioChip& chip, PulseCounterConfig config, Clock clock)
    : chip_(chip), config_(config), clock_(std::move(clock)) {
  if (!(config_.interval_s > 0) || !(config_.uSv_h_per_cps > 0))
    throw std::invalid_argument("radiation probe: interval_s and uSv_h_per_cps must be positive");
}

std::string RadiationPulseCounter::name() const {
  return "radiation(" + chip_.name() + " line " + std::to_string(config_.line) + ")";
}

void RadiationPulseCounter::open() {
  input_ = chip_.requestInput(config_.line, EdgeRequest::rising, "tunnelslam-radiation");
  interval_start_ = clock_();
  counts_ = 0;
  carried_.reset();
  error_.clear();
}

void RadiationPulseCounter::close() { input_.reset(); }

RadiationReading RadiationPulseCounter::closeInterval() {
  RadiationReading r;
  r.interval_s = config_.interval_s;
  r.stamp = interval_start_ + fromSeconds(config_.interval_s);
  r.counts = counts_;
  r.dose_rate_uSv_h = counts_ / config_.interval_s * config_.uSv_h_per_cps;
  interval_start_ = r.stamp;
  counts_ = 0;
  ++messages_;
  last_data_ = r.stamp;
  return r;
}

ReadResult<RadiationReading> RadiationPulseCounter::read(Duration timeout) {
  if (!input_) return {ReadStatus::disconnected, std::nullopt, error_.empty() ? "not open" : error_};
  const Time deadline = clock_() + timeout;
  for (;;) {
    const Time interval_end = interval_start_ + fromSeconds(config_.interval_s);
    if (carried_ && carried_->stamp >= interval_end) return {ReadStatus::message, closeInterval(), ""};
    if (carried_) {
      if (last_pulse_ && carried_->stamp - *last_pulse_ < config_.min_pulse_spacing) {
        ++ignored_;
      } else {
        ++counts_;
        last_pulse_ = carried_->stamp;
      }
      carried_.reset();
    }
    const Time now = clock_();
    const bool interval_over = now >= interval_end;
    if (!interval_over && now >= deadline) return {ReadStatus::timeout, std::nullopt, ""};
    // Once the interval is over, only edges already queued are waited for.
    GpioWait got = input_->waitEdge(interval_over ? Duration{} : std::min(deadline, interval_end) - now);
    if (interval_over && got.status == GpioWait::Status::timeout) return {ReadStatus::message, closeInterval(), ""};
    if (got.status == GpioWait::Status::error) {
      error_ = got.reason;
      input_.reset();
      return {ReadStatus::disconnected, std::nullopt, got.reason};
    }
    if (got.status == GpioWait::Status::edge && got.edge == Edge::rising) carried_ = got;
  }
}

Health RadiationPulseCounter::health() const {
  Health h;
  h.messages = messages_;
  h.last_data = last_data_;
  h.garbage = ignored_;
  h.state = input_ ? HealthState::ok : HealthState::disconnected;
  if (!input_) h.reason = error_.empty() ? "not open" : error_;
  return h;
}

std::string MarkerButton::name() const {
  return "marker(" + chip_.name() + " line " + std::to_string(config_.line) + ")";
}

void MarkerButton::open() {
  input_ = chip_.requestInput(config_.line, EdgeRequest::both, "tunnelslam-marker");
  error_.clear();
}

ReadResult<GpioEdgeEvent> MarkerButton::read(Duration timeout) {
  if (!input_) return {ReadStatus::disconnected, std::nullopt, error_.empty() ? "not open" : error_};
  const Edge press = config_.active_low ? Edge::falling : Edge::rising;
  for (;;) {
    GpioWait got = input_->waitEdge(timeout);
    if (got.status == GpioWait::Status::timeout) return {ReadStatus::timeout, std::nullopt, ""};
    if (got.status == GpioWait::Status::error) {
      error_ = got.reason;
      input_.reset();
      return {ReadStatus::disconnected, std::nullopt, got.reason};
    }
    // Contacts bounce: any edge within the debounce time of the last one is noise.
    const bool bounce = last_edge_ && got.stamp - *last_edge_ < config_.debounce;
    last_edge_ = got.stamp;
    if (bounce) {
      ++bounces_;
      continue;
    }
    if (got.edge != press) continue;
    ++presses_;
    last_data_ = got.stamp;
    return {ReadStatus::message, GpioEdgeEvent{got.stamp, config_.line, Edge::rising}, ""};
  }
}

Health MarkerButton::health() const {
  Health h;
  h.messages = presses_;
  h.last_data = last_data_;
  h.garbage = bounces_;
  h.state = input_ ? HealthState::ok : HealthState::disconnected;
  if (!input_) h.reason = error_.empty() ? "not open" : error_;
  return h;
}

StatusLed::StatusLed(GpioChip& chip, unsigned line)
    : output_(chip.requestOutput(line, true, "tunnelslam-status")), lit_(true) {}

void StatusLed::show(HealthState worst, Time now) {
  bool on = true;
  if (worst != HealthState::ok) {
    const double hz = worst == HealthState::stale ? 1.0 : 4.0;
    on = std::fmod(toSeconds(now) * hz, 1.0) < 0.5;
  }
  if (lit_ == on) return;
  output_->set(on);
  lit_ = on;
}

}  // namespace tslam::hal::devices
