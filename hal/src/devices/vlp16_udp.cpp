#include "tslam/hal/devices/vlp16_udp.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>

namespace tslam::hal::devices {

namespace vlp = codec::vlp16;

namespace {

constexpr std::int64_t kHourUs = 3'600'000'000LL;
constexpr double kPacketPeriodUs = vlp::kSequencesPerPacket * vlp::kSequenceSeconds * 1e6;  // 1327.104
constexpr std::uint8_t kReturnDual = 0x39;
constexpr std::size_t kRecentReleased = 64;

}  // namespace

Vlp16UdpLidar::Vlp16UdpLidar(Vlp16UdpConfig config) : config_(std::move(config)), assembler_(config_.cut_azimuth_deg) {
  if (config_.port < 0 || config_.port > 65535)
    throw DeviceError("vlp16: port " + std::to_string(config_.port) + " outside 0..65535");
}

void Vlp16UdpLidar::open() {
  const std::string who = "vlp16 " + config_.bind_address + ":" + std::to_string(config_.port) + ": ";
  UniqueFd fd(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (!fd.valid()) throw DeviceError(who + "cannot create a UDP socket (" + errnoText(errno) + ")");
  ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVBUF, &config_.receive_buffer_bytes, sizeof config_.receive_buffer_bytes);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(config_.port));
  if (::inet_pton(AF_INET, config_.bind_address.c_str(), &address.sin_addr) != 1)
    throw DeviceError(who + "'" + config_.bind_address + "' is not an IPv4 address");
  if (::bind(fd.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
    throw DeviceError(who + "cannot bind (" + errnoText(errno) + ")");
  socklen_t length = sizeof address;
  ::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&address), &length);
  bound_port_ = ntohs(address.sin_port);
  socket_ = std::move(fd);
  last_packet_arrival_ = SensorClock::now();  // stale counts from the open
}

ReadResult<LidarScan> Vlp16UdpLidar::read(Duration timeout) {
  if (!socket_.valid()) return {ReadStatus::disconnected, std::nullopt, "vlp16: not open"};
  const Time deadline = SensorClock::now() + timeout;
  std::vector<std::uint8_t> buffer(2048);
  for (;;) {
    if (std::optional<LidarScan> scan = release(false)) return {ReadStatus::message, std::move(scan), ""};
    const Time now = SensorClock::now();
    const WaitResult waited = now < deadline ? waitReadable(socket_.get(), deadline - now) : WaitResult::timeout;
    if (waited == WaitResult::timeout) {
      // The stream paused: what is held back for reordering will not be overtaken.
      if (std::optional<LidarScan> scan = release(true)) return {ReadStatus::message, std::move(scan), ""};
      return {ReadStatus::timeout, std::nullopt, health().reason};
    }
    const ssize_t n = ::recv(socket_.get(), buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n < 0) return {ReadStatus::disconnected, std::nullopt, "vlp16: receive failed (" + errnoText(errno) + ")"};
    receive(std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + n), SensorClock::now());
  }
}

void Vlp16UdpLidar::receive(const std::vector<std::uint8_t>& bytes, Time arrival) {
  ++stats_.datagrams;
  if (bytes.size() == vlp::kPacketBytes && bytes[vlp::kPacketBytes - 2] == kReturnDual) {
    ++stats_.dual_return;
    return;
  }
  const auto fields = vlp::decodePacket(bytes);
  if (!fields) {
    ++stats_.garbage;
    last_garbage_ = fields.error();
    return;
  }
  last_packet_arrival_ = arrival;
  const std::int64_t device_us = unwrapDeviceTime(fields->timestamp_us);
  const std::int64_t device_ns = device_us * 1000;
  const std::int64_t arrival_ns = toNanoseconds(arrival);
  if (!offset_ns_ || std::llabs(arrival_ns - (device_ns + *offset_ns_)) > 1'000'000'000LL) {
    offset_ns_ = arrival_ns - device_ns;
    last_released_us_.reset();  // a new time base: no gap or order relation to the old one
    recent_released_.clear();
  }
  const bool seen = reorder_.count(device_us) != 0 ||
                    std::find(recent_released_.begin(), recent_released_.end(), device_us) != recent_released_.end();
  if (seen) {
    ++stats_.duplicates;
  } else if (last_released_us_ && device_us < *last_released_us_) {
    ++stats_.late;
  } else {
    reorder_.emplace(device_us, bytes);
  }
}

std::int64_t Vlp16UdpLidar::unwrapDeviceTime(std::uint32_t timestamp_us) {
  if (last_timestamp_us_) {
    const std::int64_t step = std::int64_t{timestamp_us} - *last_timestamp_us_;
    if (step < -kHourUs / 2) hours_us_ += kHourUs;  // past the top of the hour
    if (step > kHourUs / 2) hours_us_ -= kHourUs;   // a late packet from before it
  }
  last_timestamp_us_ = timestamp_us;
  return hours_us_ + timestamp_us;
}

std::optional<LidarScan> Vlp16UdpLidar::release(bool all) {
  while (!reorder_.empty() && (all || reorder_.size() > static_cast<std::size_t>(config_.reorder_window_packets))) {
    auto oldest = reorder_.begin();
    const std::int64_t device_us = oldest->first;
    if (last_released_us_) {
      const double gap = static_cast<double>(device_us - *last_released_us_) / kPacketPeriodUs;
      if (gap > 1.5) stats_.lost += static_cast<std::uint64_t>(std::lround(gap)) - 1;
    }
    last_released_us_ = device_us;
    recent_released_.push_back(device_us);
    if (recent_released_.size() > kRecentReleased) recent_released_.pop_front();
    LidarPacket packet{timeFromNanoseconds(device_us * 1000 + *offset_ns_), std::move(oldest->second)};
    reorder_.erase(oldest);
    ++stats_.packets;
    if (std::optional<LidarScan> scan = assembler_.add(packet)) {
      ++stats_.scans;
      last_scan_ = scan->stamp;
      return scan;
    }
  }
  return std::nullopt;
}

Health Vlp16UdpLidar::health() const {
  Health h;
  h.last_data = last_scan_;
  h.messages = stats_.scans;
  h.garbage = stats_.garbage + stats_.dual_return;
  if (!socket_.valid()) {
    h.state = HealthState::disconnected;
    h.reason = "not open";
    return h;
  }
  const Duration silence = SensorClock::now() - last_packet_arrival_.value_or(SensorClock::now());
  if (silence > config_.stale_timeout) {
    char text[96];
    std::snprintf(text, sizeof text, "no data packet for %.2f s", toSeconds(silence));
    h.state = HealthState::stale;
    h.reason = text;
  } else {
    h.state = HealthState::ok;
  }
  if (stats_.dual_return > 0)
    h.reason += std::string(h.reason.empty() ? "" : "; ") + std::to_string(stats_.dual_return) +
                " dual-return packets dropped: set the sensor to strongest or last return";
  return h;
}

}  // namespace tslam::hal::devices
