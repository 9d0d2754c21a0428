#include "tslam/hal/log/replay_source.hpp"

#include <thread>

#include "tslam/hal/log/message_codec.hpp"

namespace tslam::hal::log {

namespace {
std::set<std::uint16_t> sensorChannels(const McapReader& reader, std::map<std::uint16_t, std::size_t>& kinds) {
  std::set<std::uint16_t> ids;
  for (const auto& [id, channel] : reader.channels()) {
    if (const auto kind = sensorKindOf(channel)) {
      kinds[id] = *kind;
      ids.insert(id);
    }
  }
  return ids;
}
}  // namespace

ReplaySource::ReplaySource(const std::filesystem::path& path, ReplayConfig config)
    : config_(config), reader_(path), cursor_(reader_, sensorChannels(reader_, kind_of_channel_)) {
  for (const auto& [id, kind] : kind_of_channel_) {
    Health& h = health_[reader_.channels().at(id).topic.substr(1)];
    h.state = HealthState::ok;
  }
}

std::optional<SensorMessage> ReplaySource::next() {
  while (!ended_) {
    std::optional<Message> m = cursor_.next();
    if (!m) break;
    const std::size_t kind = kind_of_channel_.at(m->channel_id);
    const std::string& topic = reader_.channels().at(m->channel_id).topic;
    Health& h = health_[topic.substr(1)];
    const Time stamp = timeFromNanoseconds(static_cast<std::int64_t>(m->log_time));
    try {
      SensorMessage message = decodeMessage(
          kind, m->data, stamp, reader_.path().string() + ": " + topic + " #" + std::to_string(m->sequence));
      ++h.messages;
      h.last_data = stamp;
      pace(stamp);
      return message;
    } catch (const LogError&) {
      ++h.garbage;  // undecodable: counted and skipped, as a live backend does with garbage
    }
  }
  ended_ = true;
  for (auto& [stream, h] : health_) {
    h.state = HealthState::disconnected;
    h.reason = "end of log";
  }
  return std::nullopt;
}

void ReplaySource::pace(Time stamp) {
  if (!config_.paced || config_.speed <= 0) return;
  if (!first_stamp_) {
    first_stamp_ = stamp;
    wall_start_ = std::chrono::steady_clock::now();
    return;
  }
  const auto offset = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(toSeconds(stamp - *first_stamp_) / config_.speed));
  std::this_thread::sleep_until(wall_start_ + offset);
}

std::vector<StreamHealth> ReplaySource::health() const {
  std::vector<StreamHealth> out;
  for (const auto& [stream, h] : health_) out.push_back({stream, h});
  return out;
}

}  // namespace tslam::hal::log
