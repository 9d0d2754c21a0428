#include "tslam/hal/devices/device_source.hpp"

namespace tslam::hal::devices {

DeviceSource::DeviceSource(std::vector<std::unique_ptr<DeviceStream>> streams, DeviceSourceConfig config)
    : config_(config) {
  for (auto& s : streams) {
    auto lane = std::make_unique<Lane>();
    lane->device = std::move(s);
    lane->health.reason = "not opened";
    lanes_.push_back(std::move(lane));
  }
  for (auto& lane : lanes_) lane->reader = std::thread([this, l = lane.get()] { readLoop(*l); });
}

DeviceSource::~DeviceSource() {
  stop();
  for (auto& lane : lanes_) {
    if (lane->reader.joinable()) lane->reader.join();
    lane->device->close();
  }
}

void DeviceSource::stop() {
  stop_ = true;
  changed_.notify_all();
}

void DeviceSource::finish() {
  finish_ = true;
  changed_.notify_all();
}

void DeviceSource::readLoop(Lane& lane) {
  bool opened = false;
  while (!stop_ && !finish_) {
    if (!opened) {
      try {
        lane.device->open();
        opened = true;
      } catch (const DeviceError& e) {
        {
          std::lock_guard lock(mutex_);
          lane.health.state = HealthState::disconnected;
          lane.health.reason = e.what();
        }
        std::this_thread::sleep_for(config_.reopen_interval);  // the device may be plugged in later
        continue;
      }
    }
    ReadResult<SensorMessage> r = lane.device->read(config_.read_timeout);
    const Health h = lane.device->health();
    {
      std::lock_guard lock(mutex_);
      lane.health = h;
      if (r.status == ReadStatus::message) {
        const Time stamp = stampOf(*r.message);
        lane.queue.push_back({std::move(*r.message), stamp, std::chrono::steady_clock::now()});
        if (lane.queue.size() > config_.queue_limit) {
          lane.queue.pop_front();
          ++lane.overflow;
        }
      }
      if (r.status == ReadStatus::end_of_stream) lane.ended = true;
    }
    changed_.notify_all();
    if (r.status == ReadStatus::end_of_stream) return;
    // A device that cannot be reached answers at once: do not spin on it.
    if (r.status == ReadStatus::disconnected) std::this_thread::sleep_for(config_.read_timeout);
  }
}

// The lane whose head may be handed out now, if any: the oldest head, once
// every other live lane has a message too or it has waited max_latency.
std::optional<std::size_t> DeviceSource::ready(std::chrono::steady_clock::time_point now) const {
  std::optional<std::size_t> oldest;
  for (std::size_t i = 0; i < lanes_.size(); ++i)
    if (!lanes_[i]->queue.empty() && (!oldest || lanes_[i]->queue.front().stamp < lanes_[*oldest]->queue.front().stamp))
      oldest = i;
  if (!oldest) return std::nullopt;
  const Queued& head = lanes_[*oldest]->queue.front();
  if (now - head.arrived >= config_.max_latency) return oldest;
  for (const auto& lane : lanes_)
    if (lane->queue.empty() && !lane->ended && !finish_) return std::nullopt;
  return oldest;
}

std::optional<SensorMessage> DeviceSource::next() {
  std::unique_lock lock(mutex_);
  for (;;) {
    if (stop_) return std::nullopt;
    const auto now = std::chrono::steady_clock::now();
    if (const std::optional<std::size_t> i = ready(now)) {
      Queued q = std::move(lanes_[*i]->queue.front());
      lanes_[*i]->queue.pop_front();
      if (last_out_ && q.stamp < *last_out_) {
        ++dropped_late_;
        continue;
      }
      last_out_ = q.stamp;
      return std::move(q.message);
    }
    bool all_ended = true;
    for (const auto& lane : lanes_) all_ended = all_ended && (lane->ended || finish_) && lane->queue.empty();
    if (all_ended) return std::nullopt;
    changed_.wait_for(lock, config_.read_timeout);
  }
}

std::vector<StreamHealth> DeviceSource::health() const {
  std::lock_guard lock(mutex_);
  std::vector<StreamHealth> out;
  for (const auto& lane : lanes_) {
    StreamHealth s{lane->device->stream(), lane->health};
    s.health.garbage += lane->overflow;
    out.push_back(std::move(s));
  }
  return out;
}

std::uint64_t DeviceSource::droppedLate() const {
  std::lock_guard lock(mutex_);
  return dropped_late_;
}

}  // namespace tslam::hal::devices
