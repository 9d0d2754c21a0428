#include "tslam/hal/log/replay_source.hpp"

#include <thread>

#include "tslam/hal/log/message_codec.hpp"

namespace tslam::hal::log {

namespace {
// Never empty: a cursor over no channels would read them all. A log with no
// tunnelslam sensor channel is refused, naming what it has instead.
std::set<std::uint16_t> sensorChannels(const McapReader& reader, std::map<std::uint16_t, std::size_t>& kinds) {
  std::set<std::uint16_t> ids;
  bool cdr = false;
  std::string topics;
  for (const auto& [id, channel] : reader.channels()) {
    if (const auto kind = sensorKindOf(channel)) {
      kinds[id] = *kind;
      ids.insert(id);
    }
    cdr = cdr || channel.message_encoding == "cdr";
    topics += (topics.empty() ? "" : ", ") + channel.topic + " (" + channel.message_encoding + ")";
  }
  if (ids.empty())
    throw LogError(reader.path().string() + ": no tunnelslam sensor channel (it has: " +
                   (topics.empty() ? std::string("no channels") : topics) + ")" +
                   (cdr ? "; a ROS 2 bag runs with `tunnelslam run --bag " + reader.path().string() + "`" : ""));
  return ids;
}
}  // namespace

ReplaySource::ReplaySource(const std::filesystem::path& path, ReplayConfig config)
    : config_(config), reader_(path), cursor_(reader_, sensorChannels(reader_, kind_of_channel_)) {
  for (const auto& [id, kind] : kind_of_channel_) {
    Health& h = health_[reader_.channels().at(id).topic.substr(1)];
    h.state = HealthState::ok;
  }
  const auto has = [&](std::size_t kind) {
    for (const auto& [id, k] : kind_of_channel_)
      if (k == kind) return true;
    return false;
  };
  const std::size_t scan = SensorMessage(LidarScan{}).index(), packet = SensorMessage(LidarPacket{}).index();
  assemble_ = config_.packets_to_scans && has(packet) && !has(scan);
}

std::optional<SensorMessage> ReplaySource::next() {
  for (;;) {
    if (!held_.empty() && (ended_ || releasable())) {
      SensorMessage message = std::move(held_.front());
      held_.pop_front();
      pace(stampOf(message));
      return message;
    }
    if (ended_) return std::nullopt;
    std::optional<SensorMessage> message = readDecoded();
    if (!message) continue;  // ended_ is now set
    const auto* packet = std::get_if<LidarPacket>(&*message);
    if (!assemble_ || !packet) {
      hold(std::move(*message));
    } else if (std::optional<LidarScan> scan = assembler_.add(*packet)) {
      hold(std::move(*scan));
    }
  }
}

// The front can go once no scan still being assembled is stamped before it.
bool ReplaySource::releasable() const {
  const std::optional<Time> pending = assemble_ ? assembler_.pendingStamp() : std::nullopt;
  return !pending || stampOf(held_.front()) <= *pending;
}

// Keeps held_ in stamp order; a scan goes after messages stamped at or before it.
void ReplaySource::hold(SensorMessage message) {
  const Time t = stampOf(message);
  auto it = held_.end();
  while (it != held_.begin() && stampOf(*std::prev(it)) > t) --it;
  held_.insert(it, std::move(message));
}

std::optional<SensorMessage> ReplaySource::readDecoded() {
  for (;;) {
    std::optional<Message> m = cursor_.next();
    if (!m) break;
    const Channel& channel = reader_.channels().at(m->channel_id);
    const std::string& topic = channel.topic;
    Health& h = health_[topic.substr(1)];
    const Time stamp = timeFromNanoseconds(static_cast<std::int64_t>(m->log_time));
    try {
      SensorMessage message = decodeMessage(
          channel, m->data, stamp, reader_.path().string() + ": " + topic + " #" + std::to_string(m->sequence));
      ++h.messages;
      h.last_data = stamp;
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
  if (assemble_) health_["lidar_packets"].garbage += assembler_.decodeErrors();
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
