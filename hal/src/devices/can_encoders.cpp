#include "tslam/hal/devices/can_encoders.hpp"

#include <algorithm>
#include <cstdio>

namespace tslam::hal::devices {

WheelCycleAssembler::WheelCycleAssembler(std::vector<int> node_ids, Duration cycle_window)
    : node_ids_(std::move(node_ids)), cycle_window_(cycle_window) {
  if (node_ids_.empty() || node_ids_.size() > EncoderTicks::kMaxWheels)
    throw std::invalid_argument("encoders: " + std::to_string(node_ids_.size()) + " node ids, expected 1..4");
  for (const int id : node_ids_)
    if (id < 1 || id > 127) throw std::invalid_argument("encoders: node id " + std::to_string(id) + " outside 1..127");
  last_frame_.resize(node_ids_.size());
  unwrap_.resize(node_ids_.size());
  in_cycle_.resize(node_ids_.size());
  position_.resize(node_ids_.size());
  last_heard_.resize(node_ids_.size());
}

std::optional<std::size_t> WheelCycleAssembler::wheelOf(std::uint32_t can_id) const {
  for (std::size_t w = 0; w < node_ids_.size(); ++w)
    if (can_id == codec::kTpdo1Base + static_cast<std::uint32_t>(node_ids_[w])) return w;
  return std::nullopt;
}

std::optional<EncoderTicks> WheelCycleAssembler::add(const codec::CanFrame& frame, bool remote_request, Time stamp) {
  const std::optional<std::size_t> wheel = wheelOf(frame.id);
  if (!wheel) {
    ++stats_.foreign_frames;
    return std::nullopt;
  }
  const auto pdo = codec::decodeWheelPdo(frame);
  if (remote_request || !pdo) {
    ++stats_.malformed;
    return std::nullopt;
  }
  if (isDuplicate(*wheel, frame, stamp)) {
    ++stats_.duplicates;
    return std::nullopt;
  }
  ++stats_.frames;
  last_heard_[*wheel] = stamp;
  last_frame_[*wheel] = frame;
  // A node reporting twice, or a cycle open too long: some node missed it.
  if (in_cycle_[*wheel] || (cycle_start_ && stamp - *cycle_start_ > cycle_window_)) {
    ++stats_.missed_cycles;
    restartCycle();
  }
  if (!cycle_start_) cycle_start_ = stamp;
  in_cycle_[*wheel] = frame;
  position_[*wheel] = unwrap_[*wheel].update(pdo->position_ticks);
  if (std::any_of(in_cycle_.begin(), in_cycle_.end(), [](const auto& f) { return !f; })) return std::nullopt;
  EncoderTicks out;
  out.stamp = stamp;
  out.wheel_count = static_cast<std::uint8_t>(node_ids_.size());
  std::copy(position_.begin(), position_.end(), out.position_ticks.begin());
  restartCycle();
  return out;
}

bool WheelCycleAssembler::isDuplicate(std::size_t wheel, const codec::CanFrame& frame, Time stamp) const {
  return last_heard_[wheel] && stamp - *last_heard_[wheel] <= cycle_window_ && last_frame_[wheel].data == frame.data;
}

void WheelCycleAssembler::restartCycle() {
  std::fill(in_cycle_.begin(), in_cycle_.end(), std::nullopt);
  cycle_start_.reset();
}

CanEncoderDevice::CanEncoderDevice(std::unique_ptr<CanBus> bus, CanEncoderConfig config)
    : bus_(std::move(bus)), config_(std::move(config)), assembler_(config_.node_ids, config_.cycle_window) {}

void CanEncoderDevice::open() {
  bus_->open();
  connected_ = true;
  opened_at_ = SensorClock::now();
  disconnect_reason_.clear();
}

void CanEncoderDevice::close() {
  bus_->close();
  connected_ = false;
  disconnect_reason_ = "closed";
}

bool CanEncoderDevice::reopen(std::string& reason) {
  const Time now = SensorClock::now();
  if (last_attempt_ && now - *last_attempt_ < config_.reconnect_interval) {
    reason = disconnect_reason_;
    return false;
  }
  last_attempt_ = now;
  try {
    open();
    ++reconnects_;
    return true;
  } catch (const DeviceError& e) {
    disconnect_reason_ = e.what();
    reason = disconnect_reason_;
    return false;
  }
}

ReadResult<EncoderTicks> CanEncoderDevice::read(Duration timeout) {
  const Time deadline = SensorClock::now() + timeout;
  std::string reason;
  if (!connected_ && !reopen(reason)) return {ReadStatus::disconnected, std::nullopt, reason};
  for (;;) {
    const Time now = SensorClock::now();
    if (now >= deadline) return {ReadStatus::timeout, std::nullopt, staleReason(now).value_or("")};
    const CanRead got = bus_->read(deadline - now);
    if (got.status == CanRead::Status::timeout) continue;
    if (got.status == CanRead::Status::disconnected) {
      connected_ = false;
      disconnect_reason_ = got.reason;
      bus_->close();
      return {ReadStatus::disconnected, std::nullopt, got.reason};
    }
    if (std::optional<EncoderTicks> ticks = assembler_.add(got.frame, got.remote_request, got.stamp)) {
      ++messages_;
      last_data_ = ticks->stamp;
      return {ReadStatus::message, std::move(ticks), ""};
    }
  }
}

// Names the node silent the longest, if any is past the timeout.
std::optional<std::string> CanEncoderDevice::staleReason(Time now) const {
  std::optional<std::size_t> worst;
  Duration worst_silence{};
  for (std::size_t w = 0; w < assembler_.wheels(); ++w) {
    const Duration silence = now - assembler_.lastHeard(w).value_or(opened_at_);
    if (silence > config_.stale_timeout && silence > worst_silence) {
      worst = w;
      worst_silence = silence;
    }
  }
  if (!worst) return std::nullopt;
  char text[96];
  std::snprintf(text, sizeof text, "drive node %d silent for %.2f s", assembler_.nodeId(*worst),
                toSeconds(worst_silence));
  return text;
}

Health CanEncoderDevice::health() const {
  Health h;
  h.last_data = last_data_;
  h.messages = messages_;
  const CanEncoderStats& s = assembler_.stats();
  h.garbage = s.malformed + s.duplicates + bus_->garbage();
  if (!connected_) {
    h.state = HealthState::disconnected;
    h.reason = disconnect_reason_;
  } else if (auto stale = staleReason(SensorClock::now())) {
    h.state = HealthState::stale;
    h.reason = *stale;
  } else {
    h.state = HealthState::ok;
  }
  return h;
}

CanEncoderStats CanEncoderDevice::stats() const {
  CanEncoderStats s = assembler_.stats();
  s.reconnects = reconnects_;
  return s;
}

}  // namespace tslam::hal::devices
