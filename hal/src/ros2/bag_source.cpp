#include "tslam/hal/ros2/bag_source.hpp"

#include "bag_layout.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"

namespace tslam::hal::ros2 {

BagSource::BagSource(const std::filesystem::path& path, BagConfig config)
    : config_(std::move(config)), reader_(path), layout_(detail::readLayout(reader_, config_)) {
  std::set<std::uint16_t> ids;
  for (const auto& [kind, topic] : layout_.used) {
    kind_of_channel_[topic.channel_id] = kind;
    ids.insert(topic.channel_id);
    health_[kindName(kind)].state = HealthState::ok;
  }
  cursor_.emplace(reader_, std::move(ids));  // never empty: a sensor topic was found
}

std::optional<SensorMessage> BagSource::decode(const log::Message& m, TopicKind kind, Health& health) {
  const Time log_time = timeFromNanoseconds(static_cast<std::int64_t>(m.log_time));
  const auto stamped = [&](Time header_stamp) { return header_stamp == Time{} ? log_time : header_stamp; };
  switch (kind) {
    case TopicKind::lidar: {
      PointCloud2 cloud = decodePointCloud2(m.data);
      cloud.header.stamp = stamped(cloud.header.stamp);
      return toLidarScan(cloud).scan;
    }
    case TopicKind::laser: {
      LaserScanMsg scan = decodeLaserScan(m.data);
      scan.header.stamp = stamped(scan.header.stamp);
      return toLidarScan(scan);
    }
    case TopicKind::imu: {
      ImuMsg imu = decodeImu(m.data);
      imu.sample.stamp = stamped(imu.header.stamp);
      return imu.sample;
    }
    case TopicKind::odometry: {
      OdometryMsg odom = decodeOdometry(m.data);
      odom.pose.stamp = stamped(odom.header.stamp);
      return odom.pose;
    }
    case TopicKind::rgbd: {
      RgbdMsg rgbd = decodeRgbd(m.data);
      RgbdFrame frame = toRgbdFrame(rgbd.rgb_info, rgbd.rgb, rgbd.depth);
      frame.stamp = stamped(rgbd.header.stamp);
      return frame;
    }
    case TopicKind::colour:
    case TopicKind::depth: {
      ImageMsg image = decodeImage(m.data);
      image.header.stamp = stamped(image.header.stamp);
      const auto frame = kind == TopicKind::colour ? camera_.addColour(std::move(image)) : camera_.addDepth(std::move(image));
      if (!frame) return std::nullopt;
      return *frame;
    }
    case TopicKind::camera_info: camera_.addInfo(decodeCameraInfo(m.data)); return std::nullopt;
  }
  ++health.garbage;
  return std::nullopt;
}

// Reads one message into the reorder queue; false at the end of the bag.
bool BagSource::readOne() {
  std::optional<log::Message> m;
  try {
    m = cursor_->next();
  } catch (const log::LogError& e) {
    error_ = e.what();  // a corrupt chunk: the run ends here with what came before
    return false;
  }
  if (!m) return false;
  const TopicKind kind = kind_of_channel_.at(m->channel_id);
  Health& h = health_[kindName(kind)];
  latest_log_time_ = std::max(latest_log_time_, m->log_time);
  try {
    if (auto message = decode(*m, kind, h)) {
      const Time stamp = stampOf(*message);
      if (last_served_ && stamp < *last_served_) {
        ++h.garbage;  // stamped before what was already served: later than the reorder window allows
        return true;
      }
      ++h.messages;
      h.last_data = stamp;
      pending_.push({stamp, order_++, std::move(*message)});
    }
  } catch (const CdrError&) {
    ++h.garbage;  // undecodable: counted and skipped, as a live backend does with garbage
  }
  return true;
}

std::optional<SensorMessage> BagSource::next() {
  const auto window = fromSeconds(config_.reorder_window_s);
  for (;;) {
    if (!pending_.empty()) {
      const Time front = pending_.top().stamp;
      const Time latest = timeFromNanoseconds(static_cast<std::int64_t>(latest_log_time_));
      if (ended_ || latest - front > window) {
        SensorMessage message = pending_.top().message;
        pending_.pop();
        last_served_ = front;
        return message;
      }
    }
    if (ended_) return std::nullopt;
    if (!readOne()) {
      ended_ = true;
      for (auto& [stream, h] : health_) {
        h.state = HealthState::disconnected;
        h.reason = error_.empty() ? "end of bag" : error_;
      }
    }
  }
}

std::vector<StreamHealth> BagSource::health() const {
  std::vector<StreamHealth> out;
  for (const auto& [stream, h] : health_) out.push_back({stream, h});
  return out;
}

}  // namespace tslam::hal::ros2
