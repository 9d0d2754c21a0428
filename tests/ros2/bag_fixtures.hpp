#pragma once
// Test fixtures: ROS 2 bags written by the official libraries (make_bag.mjs:
// @mcap/core + @foxglove/rosmsg2-serialization), from a plan of messages the
// C++ side lays out as the ROS message objects (JSON) and a blob of bulk bytes.
#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>

#include "tslam/hal/messages.hpp"

namespace tslam::test::ros2 {

// Installs the npm packages (once per build folder, under a lock) and says
// why not when node, npm or the registry is missing: the caller skips.
std::optional<std::string> whyNoNode();

class BagPlan {
 public:
  explicit BagPlan(std::filesystem::path dir);
  // definition: a ros2msg text for a type the common definitions lack.
  void channel(const std::string& topic, const std::string& type, const std::string& definition = {},
               const std::string& encoding = "cdr");
  void message(const std::string& topic, std::uint64_t log_time_ns, const nlohmann::json& msg);
  void rawMessage(const std::string& topic, std::uint64_t log_time_ns, std::span<const std::uint8_t> bytes);
  void metadata(const std::string& name, const std::map<std::string, std::string>& entries);
  // A uint8[] field's value: the bytes go to the blob.
  nlohmann::json blob(std::span<const std::uint8_t> bytes);
  void chunkSize(std::size_t bytes) { chunk_size_ = bytes; }
  // Writes the bag with node; throws std::runtime_error with node's output on failure.
  void write(const std::filesystem::path& bag);

 private:
  std::filesystem::path dir_;
  std::ofstream messages_, blob_;
  std::uint64_t blob_size_ = 0;
  nlohmann::json channels_ = nlohmann::json::array(), metadata_ = nlohmann::json::array();
  std::size_t chunk_size_ = 1 << 20;
};

nlohmann::json header(hal::Time stamp, const std::string& frame_id);
// x, y, z, intensity (float32), ring (uint16), time (float32, s after the
// stamp); lean: x, y, z, time only (a quarter fewer bytes for long surveys).
nlohmann::json pointCloud2(const hal::LidarScan& scan, const std::string& frame_id, BagPlan& plan, bool lean = false);
nlohmann::json imu(const hal::ImuSample& sample, const std::string& frame_id);
nlohmann::json odometry(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot, const Eigen::Vector3d& v_robot_m_s,
                        const Eigen::Vector3d& w_robot_rad_s);
nlohmann::json tfStatic(hal::Time stamp, const std::vector<std::pair<std::string, Eigen::Isometry3d>>& T_base_child);

}  // namespace tslam::test::ros2
