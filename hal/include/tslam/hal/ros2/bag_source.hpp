#pragma once
// A ROS 2 bag in MCAP (rosbag2's mcap storage: CDR messages, each channel's
// schema the ros2msg definition of its type) as a MessageSource. Topics are
// found by type: sensor_msgs/msg/PointCloud2 ("lidar"), sensor_msgs/msg/
// LaserScan ("laser", planar), sensor_msgs/msg/Imu ("imu"), nav_msgs/msg/
// Odometry ("odometry"), an RGB-D camera as realsense2_camera_msgs/msg/RGBD
// ("rgbd") or as sensor_msgs/msg/Image colour ("colour", rgb8/bgr8) + depth
// ("depth", 16UC1/32FC1, registered to colour) + sensor_msgs/msg/CameraInfo
// ("camera_info", in the colour image's namespace when there are several),
// paired by stamp (camera_pairing.hpp); tf2_msgs/msg/TFMessage on /tf_static gives the
// sensors' mounting. A bag with several topics of a kind needs the one to use
// named (BagConfig::topics, `--topic KIND=NAME`); topics of other types are
// listed and skipped. Message time is the header stamp (the log time where
// the stamp is zero); messages are served in stamp order through a reorder
// window, since a bag is in log-time order and a sweep is stamped at its start.
#include <filesystem>
#include <map>
#include <optional>
#include <queue>
#include <stdexcept>
#include <string>
#include <vector>

#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/ros2/camera_pairing.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::hal::ros2 {

// A bag that cannot be run on; the message names the file and the topic.
class BagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class TopicKind : std::uint8_t { lidar, laser, imu, odometry, rgbd, colour, depth, camera_info };
const char* kindName(TopicKind kind) noexcept;
std::optional<TopicKind> kindFromName(const std::string& name);
// "color" is read as "colour".
// The ROS 2 type read for a kind, e.g. "sensor_msgs/msg/PointCloud2".
const char* typeOf(TopicKind kind) noexcept;

struct BagConfig {
  std::map<TopicKind, std::string> topics;  // chosen topic per kind; unset: found by type
  double reorder_window_s = 1.0;            // a message may be logged this long after its stamp
};

struct BagTopic {
  std::string topic;
  std::string type;      // the schema name
  std::string encoding;  // the channel's message encoding
  std::uint64_t messages = 0;
  std::uint16_t channel_id = 0;
};

struct BagLayout {
  std::map<TopicKind, BagTopic> used;
  std::vector<BagTopic> skipped;  // unknown types, and known ones not chosen
  std::map<TopicKind, std::string> frame_ids;  // each used sensor's header.frame_id (first message)
  std::string base_frame;                      // odometry child frame, else base_link, else the tf root
  // T_base_<sensor> for each used sensor whose frame /tf_static connects to the base.
  std::map<TopicKind, Eigen::Isometry3d> T_base_sensor;
};
std::string describeLayout(const BagLayout& layout);

class BagSource final : public MessageSource {
 public:
  // Reads the summary, chooses the topics and reads /tf_static; throws
  // BagError (no sensor topic, a chosen topic missing or of another type or
  // encoding, several candidates) or log::LogError (the file).
  explicit BagSource(const std::filesystem::path& path, BagConfig config = {});

  std::optional<SensorMessage> next() override;
  std::vector<StreamHealth> health() const override;

  const BagLayout& layout() const noexcept { return layout_; }
  const log::McapReader& reader() const noexcept { return reader_; }
  bool planar() const noexcept { return layout_.used.count(TopicKind::laser) > 0; }
  bool hasCamera() const noexcept {
    return layout_.used.count(TopicKind::rgbd) > 0 || layout_.used.count(TopicKind::colour) > 0;
  }
  // Why the bag ended early (a corrupt chunk: log::LogError's message); empty
  // when it was read to its end.
  const std::string& error() const noexcept { return error_; }

 private:
  struct Pending {
    Time stamp;
    std::uint64_t order;
    SensorMessage message;
    bool operator>(const Pending& o) const noexcept { return stamp != o.stamp ? stamp > o.stamp : order > o.order; }
  };
  std::optional<SensorMessage> decode(const log::Message& m, TopicKind kind, Health& health);
  bool readOne();

  BagConfig config_;
  log::McapReader reader_;
  BagLayout layout_;
  std::map<std::uint16_t, TopicKind> kind_of_channel_;
  std::optional<log::MessageCursor> cursor_;
  CameraPairing camera_;
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> pending_;
  std::uint64_t order_ = 0;
  std::uint64_t latest_log_time_ = 0;
  std::optional<Time> last_served_;
  bool ended_ = false;
  std::string error_;
  std::map<std::string, Health> health_;
};

}  // namespace tslam::hal::ros2
