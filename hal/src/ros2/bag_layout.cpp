#include "bag_layout.hpp"

#include <sstream>

#include "tslam/hal/ros2/ros2_messages.hpp"

namespace tslam::hal::ros2 {

namespace {

constexpr TopicKind kKinds[] = {TopicKind::lidar, TopicKind::laser, TopicKind::imu, TopicKind::odometry,
                                TopicKind::rgbd,  TopicKind::colour, TopicKind::depth, TopicKind::camera_info};
// Kinds found by their type alone (the camera's images share one type).
constexpr TopicKind kByType[] = {TopicKind::lidar, TopicKind::laser, TopicKind::imu, TopicKind::odometry,
                                 TopicKind::rgbd};
constexpr const char* kTfMessage = "tf2_msgs/msg/TFMessage";

std::string topicList(const std::vector<BagTopic>& topics) {
  std::string out;
  for (const BagTopic& t : topics) out += (out.empty() ? "" : ", ") + t.topic + " (" + t.type + ")";
  return out.empty() ? "none" : out;
}

std::vector<BagTopic> allTopics(const log::McapReader& reader) {
  std::vector<BagTopic> topics;
  for (const auto& [id, channel] : reader.channels()) {
    BagTopic t;
    t.topic = channel.topic;
    t.channel_id = id;
    t.encoding = channel.message_encoding;
    const auto schema = reader.schemas().find(channel.schema_id);
    t.type = schema == reader.schemas().end() ? "(no schema)" : schema->second.name;
    const auto count = reader.statistics().channel_message_counts.find(id);
    t.messages = count == reader.statistics().channel_message_counts.end() ? 0 : count->second;
    topics.push_back(std::move(t));
  }
  return topics;
}

void requireCdr(const log::McapReader& reader, const BagTopic& t) {
  if (t.encoding != "cdr")
    throw BagError(reader.path().string() + ": topic " + t.topic + " (" + t.type + ", channel " +
                   std::to_string(t.channel_id) + ") has message encoding '" + t.encoding +
                   "': only ROS 2 'cdr' is read");
}

// The first message's encoding of an Image topic ("" if it has none).
std::string firstImageEncoding(const log::McapReader& reader, std::uint16_t channel_id) {
  log::MessageCursor cursor(reader, {channel_id});
  const auto m = cursor.next();
  if (!m) return {};
  try {
    return decodeImage(m->data).encoding;
  } catch (const CdrError&) {
    return {};  // the stream's own decoding reports it, message by message
  }
}

// Whether a topic of a kind's type can be that kind: an Image is colour or
// depth by its encoding; CameraInfo is the colour camera's when it shares
// the colour image's namespace (or is the only one).
bool fits(const log::McapReader& reader, const BagTopic& t, TopicKind kind) {
  if (kind == TopicKind::colour) return isColourEncoding(firstImageEncoding(reader, t.channel_id));
  if (kind == TopicKind::depth) return isDepthEncoding(firstImageEncoding(reader, t.channel_id));
  return true;
}

std::string parentOf(const std::string& topic) { return topic.substr(0, topic.rfind('/')); }

// The topic of a kind: the one named in the config, else the only one of its
// type that fits it (for camera_info, the one beside the colour image).
std::optional<BagTopic> choose(const log::McapReader& reader, const std::vector<BagTopic>& topics, TopicKind kind,
                               const BagConfig& config, const std::string& colour_topic = {}) {
  const std::string file = reader.path().string();
  if (const auto named = config.topics.find(kind); named != config.topics.end()) {
    for (const BagTopic& t : topics) {
      if (t.topic != named->second) continue;
      if (t.type != typeOf(kind))
        throw BagError(file + ": --topic " + kindName(kind) + "=" + t.topic + " is a " + t.type + ", not a " +
                       typeOf(kind));
      requireCdr(reader, t);
      return t;
    }
    throw BagError(file + ": --topic " + std::string(kindName(kind)) + "=" + named->second +
                   ": no such topic; the bag has " + topicList(topics));
  }
  std::vector<BagTopic> candidates;
  for (const BagTopic& t : topics)
    if (t.type == typeOf(kind) && fits(reader, t, kind)) candidates.push_back(t);
  if (kind == TopicKind::camera_info && candidates.size() > 1)
    std::erase_if(candidates, [&](const BagTopic& t) { return parentOf(t.topic) != parentOf(colour_topic); });
  if (candidates.empty()) return std::nullopt;
  if (candidates.size() > 1)
    throw BagError(file + ": " + std::to_string(candidates.size()) + " " + typeOf(kind) + " topics (" +
                   topicList(candidates) + "): choose one with --topic " + kindName(kind) + "=NAME");
  requireCdr(reader, candidates.front());
  return candidates.front();
}

// The first message's header.frame_id of a channel (every header starts the message).
std::string firstFrameId(const log::McapReader& reader, std::uint16_t channel_id) {
  log::MessageCursor cursor(reader, {channel_id});
  const auto m = cursor.next();
  if (!m) return {};
  CdrReader r(m->data);
  r.read<std::int32_t>("header.stamp.sec");
  r.read<std::uint32_t>("header.stamp.nanosec");
  return r.readString("header.frame_id");
}

// Every frame's pose in its tree's root, from the static transforms.
struct FrameTree {
  std::map<std::string, TransformStamped> parent_of;  // by child frame
  std::optional<Eigen::Isometry3d> T_root_frame(const std::string& frame, std::string* root) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    std::string at = frame;
    for (std::size_t depth = 0; depth <= parent_of.size(); ++depth) {
      const auto it = parent_of.find(at);
      if (it == parent_of.end()) {
        *root = at;
        return T;
      }
      T = it->second.T_parent_child * T;
      at = it->second.header.frame_id;
    }
    return std::nullopt;  // a cycle
  }
};

// The chunks holding a channel's messages, from the chunk indexes (every
// chunk when the writer left the message indexes out): /tf_static is read
// without decompressing the whole bag.
std::vector<log::ChunkIndex> chunksWith(const log::McapReader& reader, std::uint16_t channel_id) {
  std::vector<log::ChunkIndex> out;
  for (const log::ChunkIndex& c : reader.chunkIndexes())
    if (c.message_index_offsets.empty() || c.message_index_offsets.count(channel_id)) out.push_back(c);
  return out;
}

FrameTree readStaticTransforms(const log::McapReader& reader, const std::vector<BagTopic>& topics) {
  FrameTree tree;
  for (const BagTopic& t : topics) {
    if (t.topic != "/tf_static" || t.type != kTfMessage) continue;
    requireCdr(reader, t);
    for (const log::ChunkIndex& chunk : chunksWith(reader, t.channel_id))
      for (const log::Message& m : reader.readChunk(chunk)) {
        if (m.channel_id != t.channel_id) continue;
        try {
          for (TransformStamped& tf : decodeTfMessage(m.data)) tree.parent_of[tf.child_frame_id] = std::move(tf);
        } catch (const CdrError& e) {
          throw BagError(reader.path().string() + ": /tf_static #" + std::to_string(m.sequence) + ": " + e.what());
        }
      }
  }
  return tree;
}

std::string baseFrame(const log::McapReader& reader, const BagLayout& layout, const FrameTree& tree) {
  if (const auto odom = layout.used.find(TopicKind::odometry); odom != layout.used.end()) {
    log::MessageCursor cursor(reader, {odom->second.channel_id});
    if (const auto m = cursor.next()) {
      try {
        const std::string child = decodeOdometry(m->data).child_frame_id;
        if (!child.empty()) return child;
      } catch (const CdrError&) {
        // the stream's own decoding reports it, message by message
      }
    }
  }
  for (const auto& [child, tf] : tree.parent_of)
    if (child == "base_link" || tf.header.frame_id == "base_link") return "base_link";
  return {};
}

// Colour, depth and CameraInfo together, or none of them: a camera without
// depth makes no cloud, images without CameraInfo have no intrinsics.
void chooseCameraTopics(const log::McapReader& reader, const std::vector<BagTopic>& topics, const BagConfig& config,
                        BagLayout& layout) {
  const auto colour = choose(reader, topics, TopicKind::colour, config);
  const auto depth = choose(reader, topics, TopicKind::depth, config);
  if (!colour || !depth) return;
  const auto info = choose(reader, topics, TopicKind::camera_info, config, colour->topic);
  if (!info)
    throw BagError(reader.path().string() + ": colour " + colour->topic + " and depth " + depth->topic +
                   " but no sensor_msgs/msg/CameraInfo beside the colour image: the camera's intrinsics are unknown "
                   "(name one with --topic camera_info=NAME)");
  layout.used[TopicKind::colour] = *colour;
  layout.used[TopicKind::depth] = *depth;
  layout.used[TopicKind::camera_info] = *info;
}

}  // namespace

const char* kindName(TopicKind kind) noexcept {
  switch (kind) {
    case TopicKind::lidar: return "lidar";
    case TopicKind::laser: return "laser";
    case TopicKind::imu: return "imu";
    case TopicKind::odometry: return "odometry";
    case TopicKind::rgbd: return "rgbd";
    case TopicKind::colour: return "colour";
    case TopicKind::depth: return "depth";
    case TopicKind::camera_info: return "camera_info";
  }
  return "?";
}

std::optional<TopicKind> kindFromName(const std::string& name) {
  if (name == "color") return TopicKind::colour;
  for (const TopicKind k : kKinds)
    if (name == kindName(k)) return k;
  return std::nullopt;
}

const char* typeOf(TopicKind kind) noexcept {
  switch (kind) {
    case TopicKind::lidar: return "sensor_msgs/msg/PointCloud2";
    case TopicKind::laser: return "sensor_msgs/msg/LaserScan";
    case TopicKind::imu: return "sensor_msgs/msg/Imu";
    case TopicKind::odometry: return "nav_msgs/msg/Odometry";
    case TopicKind::rgbd: return "realsense2_camera_msgs/msg/RGBD";
    case TopicKind::colour:
    case TopicKind::depth: return "sensor_msgs/msg/Image";
    case TopicKind::camera_info: return "sensor_msgs/msg/CameraInfo";
  }
  return "?";
}

std::string describeLayout(const BagLayout& layout) {
  std::ostringstream o;
  for (const auto& [kind, t] : layout.used) {
    o << "  " << kindName(kind) << ": " << t.topic << " (" << t.type << ", " << t.messages << " messages";
    if (const auto f = layout.frame_ids.find(kind); f != layout.frame_ids.end() && !f->second.empty())
      o << ", frame " << f->second;
    o << (layout.T_base_sensor.count(kind) ? ", mounting from /tf_static" : "") << ")\n";
  }
  for (const BagTopic& t : layout.skipped) o << "  skipped: " << t.topic << " (" << t.type << ")\n";
  return o.str();
}

namespace detail {

BagLayout readLayout(const log::McapReader& reader, const BagConfig& config) {
  const std::vector<BagTopic> topics = allTopics(reader);
  BagLayout layout;
  for (const TopicKind kind : kByType)
    if (auto t = choose(reader, topics, kind, config)) layout.used[kind] = std::move(*t);
  // A 3D cloud and a planar scan: the cloud, unless the laser was asked for.
  if (layout.used.count(TopicKind::lidar) && layout.used.count(TopicKind::laser))
    layout.used.erase(config.topics.count(TopicKind::laser) ? TopicKind::lidar : TopicKind::laser);
  if (!layout.used.count(TopicKind::rgbd)) chooseCameraTopics(reader, topics, config, layout);
  if (!layout.used.count(TopicKind::lidar) && !layout.used.count(TopicKind::laser) &&
      !layout.used.count(TopicKind::rgbd) && !layout.used.count(TopicKind::colour))
    throw BagError(reader.path().string() + ": no sensor_msgs/msg/PointCloud2, sensor_msgs/msg/LaserScan or " +
                   "RGB-D camera (colour + depth Image with CameraInfo, or realsense2_camera_msgs/msg/RGBD) topic; " +
                   "the bag has " + topicList(topics));
  for (const BagTopic& t : topics) {
    bool used = t.topic == "/tf_static" && t.type == kTfMessage;
    for (const auto& [kind, u] : layout.used) used = used || u.channel_id == t.channel_id;
    if (!used) layout.skipped.push_back(t);
  }
  const FrameTree tree = readStaticTransforms(reader, topics);
  layout.base_frame = baseFrame(reader, layout, tree);
  for (const auto& [kind, t] : layout.used) {
    if (kind == TopicKind::odometry || kind == TopicKind::depth || kind == TopicKind::camera_info) continue;
    try {
      layout.frame_ids[kind] = firstFrameId(reader, t.channel_id);
    } catch (const CdrError& e) {
      throw BagError(reader.path().string() + ": " + t.topic + ": first message: " + e.what());
    }
    std::string sensor_root, base_root;
    const auto T_root_sensor = tree.T_root_frame(layout.frame_ids[kind], &sensor_root);
    const auto T_root_base = tree.T_root_frame(layout.base_frame, &base_root);
    if (!layout.base_frame.empty() && T_root_sensor && T_root_base && sensor_root == base_root)
      layout.T_base_sensor[kind] = T_root_base->inverse() * *T_root_sensor;
  }
  return layout;
}

}  // namespace detail
}  // namespace tslam::hal::ros2
