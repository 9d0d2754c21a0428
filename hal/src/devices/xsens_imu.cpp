#include "tslam/hal/devices/xsens_imu.hpp"

#include <cmath>
#include <cstdio>

namespace tslam::hal::devices {

namespace xs = codec::xsens;

void XsensImuDevice::open() {
  port_.open(config_.port, config_.baud);
  connected_ = true;
  disconnect_reason_.clear();
  opened_at_ = SensorClock::now();
  // A new connection starts with no partial message. The clock offset is
  // kept: a sensor that restarted shows as a jump and re-anchors it.
  framer_checksum_base_ += framer_.checksumErrors();
  framer_skipped_base_ += framer_.skippedBytes();
  framer_ = xs::XbusFramer{};
}

void XsensImuDevice::close() {
  port_.close();
  connected_ = false;
  disconnect_reason_ = "closed";
}

bool XsensImuDevice::reopen(std::string& reason) {
  const Time now = SensorClock::now();
  if (last_attempt_ && now - *last_attempt_ < config_.reconnect_interval) {
    reason = disconnect_reason_;
    return false;
  }
  last_attempt_ = now;
  try {
    open();
    ++stats_.reconnects;
    return true;
  } catch (const DeviceError& e) {
    disconnect_reason_ = e.what();
    reason = disconnect_reason_;
    return false;
  }
}

ReadResult<ImuSample> XsensImuDevice::read(Duration timeout) {
  std::string reason;
  if (!connected_ && !reopen(reason)) return {ReadStatus::disconnected, std::nullopt, reason};
  const Time deadline = SensorClock::now() + timeout;
  for (;;) {
    if (std::optional<ImuSample> sample = nextSample(last_arrival_.value_or(SensorClock::now())))
      return {ReadStatus::message, std::move(sample), ""};
    const Time now = SensorClock::now();
    if (now >= deadline) return {ReadStatus::timeout, std::nullopt, health().reason};
    SerialRead got = port_.read(deadline - now);
    if (got.status == SerialRead::Status::disconnected) {
      port_.close();
      connected_ = false;
      disconnect_reason_ = got.reason;
      return {ReadStatus::disconnected, std::nullopt, got.reason};
    }
    if (got.status == SerialRead::Status::data) {
      last_arrival_ = SensorClock::now();
      framer_.feed(got.bytes);
    }
  }
}

std::optional<ImuSample> XsensImuDevice::nextSample(Time arrival) {
  while (std::optional<xs::XbusMessage> message = framer_.next()) {
    if (message->mid != xs::kMidMtData2) {
      ++stats_.other_messages;
      continue;
    }
    const auto data = xs::decodeMtData2(*message);
    if (!data || !data->acceleration_m_s2 || !data->rate_of_turn_rad_s) {
      ++stats_.decode_errors;
      continue;
    }
    if (std::optional<ImuSample> sample = toSample(*data, arrival)) return sample;
  }
  return std::nullopt;
}

std::optional<ImuSample> XsensImuDevice::toSample(const xs::MtData2Sample& data, Time arrival) {
  if (data.packet_counter) {
    if (last_counter_ && *data.packet_counter == *last_counter_) {
      ++stats_.out_of_order;  // the same sample again
      return std::nullopt;
    }
    if (last_counter_) stats_.lost += static_cast<std::uint16_t>(*data.packet_counter - *last_counter_ - 1);
    last_counter_ = data.packet_counter;
  }
  ImuSample sample;
  sample.stamp = arrival;
  if (data.sample_time_fine) {
    if (last_fine_ && *data.sample_time_fine<*last_fine_&& * last_fine_ - *data.sample_time_fine> 0x80000000u)
      ++fine_wraps_;
    last_fine_ = data.sample_time_fine;
    const auto ticks = static_cast<double>((fine_wraps_ << 32) + *data.sample_time_fine);
    const auto device_ns = static_cast<std::int64_t>(std::llround(ticks / xs::kSampleTimeFineHz * 1e9));
    const std::int64_t arrival_ns = toNanoseconds(arrival);
    if (!offset_ns_ || std::llabs(arrival_ns - (device_ns + *offset_ns_)) > 1'000'000'000LL)
      offset_ns_ = arrival_ns - device_ns;
    sample.stamp = timeFromNanoseconds(device_ns + *offset_ns_);
  }
  if (last_stamp_ && sample.stamp <= *last_stamp_) {
    ++stats_.out_of_order;
    return std::nullopt;
  }
  last_stamp_ = sample.stamp;
  sample.linear_acceleration_m_s2 = data.acceleration_m_s2->cast<double>();
  sample.angular_velocity_rad_s = data.rate_of_turn_rad_s->cast<double>();
  ++stats_.samples;
  return sample;
}

XsensImuStats XsensImuDevice::stats() const {
  XsensImuStats s = stats_;
  s.checksum_errors = framer_checksum_base_ + framer_.checksumErrors();
  s.skipped_bytes = framer_skipped_base_ + framer_.skippedBytes();
  return s;
}

Health XsensImuDevice::health() const {
  Health h;
  const XsensImuStats s = stats();
  h.messages = s.samples;
  h.last_data = last_stamp_;
  h.garbage = s.checksum_errors + s.skipped_bytes + s.decode_errors;
  if (!connected_) {
    h.state = HealthState::disconnected;
    h.reason = disconnect_reason_;
    return h;
  }
  const Duration silence = SensorClock::now() - std::max(last_arrival_.value_or(opened_at_), opened_at_);
  if (silence > config_.stale_timeout) {
    char text[64];
    std::snprintf(text, sizeof text, "no IMU data for %.2f s", toSeconds(silence));
    h.state = HealthState::stale;
    h.reason = text;
  } else {
    h.state = HealthState::ok;
  }
  return h;
}

}  // namespace tslam::hal::devices
