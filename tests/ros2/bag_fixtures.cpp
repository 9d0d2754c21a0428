#include "bag_fixtures.hpp"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "test_support.hpp"

namespace tslam::test::ros2 {

namespace {

bool have(const char* tool) { return std::system((std::string(tool) + " --version >/dev/null 2>&1").c_str()) == 0; }

nlohmann::json vector3(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
nlohmann::json quaternion(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
nlohmann::json zeros(std::size_t n) { return nlohmann::json(std::vector<double>(n, 0.0)); }

}  // namespace

std::optional<std::string> whyNoNode() {
  if (!have("node") || !have("npm")) return "node or npm not installed: the ROS 2 bag fixtures need them";
  const std::string prefix = TSLAM_ROS2_NPM_DIR;
  if (std::filesystem::exists(prefix + "/node_modules/@foxglove/rosmsg-msgs-common/package.json")) return std::nullopt;
  std::filesystem::create_directories(prefix);
  // Under a lock: the suite's test cases run as parallel processes.
  const std::string cmd = "flock '" + prefix + ".lock' npm install --prefix '" + prefix +
                          "' --no-audit --no-fund --loglevel=error @mcap/core@2 @foxglove/rosmsg2-serialization@3 "
                          "@foxglove/rosmsg@5 @foxglove/rosmsg-msgs-common@3 >'" +
                          prefix + ".log' 2>&1";
  if (std::system(cmd.c_str()) != 0)
    return "npm could not install @mcap/core and @foxglove/rosmsg2-serialization (offline?); see " + prefix + ".log";
  return std::nullopt;
}

BagPlan::BagPlan(std::filesystem::path dir)
    : dir_(std::move(dir)), messages_(dir_ / "messages.jsonl"), blob_(dir_ / "blob.bin", std::ios::binary) {}

void BagPlan::channel(const std::string& topic, const std::string& type, const std::string& definition,
                      const std::string& encoding) {
  nlohmann::json c{{"topic", topic}, {"type", type}, {"encoding", encoding}};
  if (!definition.empty()) c["definition"] = definition;
  channels_.push_back(c);
}

void BagPlan::message(const std::string& topic, std::uint64_t log_time_ns, const nlohmann::json& msg) {
  messages_ << nlohmann::json{{"topic", topic}, {"log_time", std::to_string(log_time_ns)}, {"msg", msg}}.dump()
            << "\n";
}

void BagPlan::rawMessage(const std::string& topic, std::uint64_t log_time_ns, std::span<const std::uint8_t> bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t{bytes[i]} << 16) | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                            (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    b64 += table[(n >> 18) & 63];
    b64 += table[(n >> 12) & 63];
    b64 += i + 1 < bytes.size() ? table[(n >> 6) & 63] : '=';
    b64 += i + 2 < bytes.size() ? table[n & 63] : '=';
  }
  messages_ << nlohmann::json{{"topic", topic}, {"log_time", std::to_string(log_time_ns)}, {"raw_b64", b64}}.dump()
            << "\n";
}

void BagPlan::metadata(const std::string& name, const std::map<std::string, std::string>& entries) {
  metadata_.push_back({{"name", name}, {"entries", entries}});
}

nlohmann::json BagPlan::blob(std::span<const std::uint8_t> bytes) {
  blob_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  const nlohmann::json ref{{"blob", {blob_size_, bytes.size()}}};
  blob_size_ += bytes.size();
  return ref;
}

void BagPlan::write(const std::filesystem::path& bag) {
  messages_.close();
  blob_.close();
  writeFile(dir_ / "plan.json", nlohmann::json{{"channels", channels_},
                                               {"metadata", metadata_},
                                               {"messages", "messages.jsonl"},
                                               {"blob", "blob.bin"},
                                               {"chunk_size", chunk_size_}}
                                    .dump());
  const std::string log = (dir_ / "make_bag.log").string();
  const std::string cmd = "node '" TSLAM_ROS2_MAKE_BAG "' '" TSLAM_ROS2_NPM_DIR "' '" + (dir_ / "plan.json").string() +
                          "' '" + bag.string() + "' >'" + log + "' 2>&1";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("make_bag.mjs failed:\n" + readFile(log));
  std::filesystem::remove(dir_ / "blob.bin");
}

nlohmann::json header(hal::Time stamp, const std::string& frame_id) {
  const std::int64_t ns = stamp.time_since_epoch().count();
  return {{"stamp", {{"sec", ns / 1'000'000'000}, {"nanosec", ns % 1'000'000'000}}}, {"frame_id", frame_id}};
}

nlohmann::json pointCloud2(const hal::LidarScan& scan, const std::string& frame_id, BagPlan& plan, bool lean) {
  const std::uint32_t step = lean ? 16 : 22;
  const std::uint32_t time_at = lean ? 12 : 18;
  std::vector<std::uint8_t> data(scan.points.size() * step);
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    const hal::LidarPoint& p = scan.points[i];
    std::uint8_t* at = data.data() + i * step;
    const float xyzi[4] = {p.x, p.y, p.z, p.intensity};
    std::memcpy(at, xyzi, lean ? 12 : 16);
    if (!lean) std::memcpy(at + 16, &p.ring, 2);
    std::memcpy(at + time_at, &p.time_offset_s, 4);
  }
  const auto field = [](const char* name, std::uint32_t offset, int datatype) {
    return nlohmann::json{{"name", name}, {"offset", offset}, {"datatype", datatype}, {"count", 1}};
  };
  nlohmann::json fields = {field("x", 0, 7), field("y", 4, 7), field("z", 8, 7)};
  if (!lean) {
    fields.push_back(field("intensity", 12, 7));
    fields.push_back(field("ring", 16, 4));
  }
  fields.push_back(field("time", time_at, 7));
  return {{"header", header(scan.stamp, frame_id)},
          {"height", 1},
          {"width", scan.points.size()},
          {"fields", fields},
          {"is_bigendian", false},
          {"point_step", step},
          {"row_step", step * scan.points.size()},
          {"data", plan.blob(data)},
          {"is_dense", true}};
}

nlohmann::json imu(const hal::ImuSample& sample, const std::string& frame_id) {
  nlohmann::json unknown = zeros(9);
  unknown[0] = -1.0;  // REP 145: no orientation estimate
  return {{"header", header(sample.stamp, frame_id)},
          {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}},
          {"orientation_covariance", unknown},
          {"angular_velocity", vector3(sample.angular_velocity_rad_s)},
          {"angular_velocity_covariance", zeros(9)},
          {"linear_acceleration", vector3(sample.linear_acceleration_m_s2)},
          {"linear_acceleration_covariance", zeros(9)}};
}

nlohmann::json odometry(hal::Time stamp, const Eigen::Isometry3d& T_odom_robot, const Eigen::Vector3d& v_robot_m_s,
                        const Eigen::Vector3d& w_robot_rad_s) {
  return {{"header", header(stamp, "odom")},
          {"child_frame_id", "base_link"},
          {"pose",
           {{"pose", {{"position", vector3(T_odom_robot.translation())}, {"orientation", quaternion(T_odom_robot.linear())}}},
            {"covariance", zeros(36)}}},
          {"twist", {{"twist", {{"linear", vector3(v_robot_m_s)}, {"angular", vector3(w_robot_rad_s)}}},
                     {"covariance", zeros(36)}}}};
}

nlohmann::json tfStatic(hal::Time stamp, const std::vector<std::pair<std::string, Eigen::Isometry3d>>& T_base_child) {
  nlohmann::json transforms = nlohmann::json::array();
  for (const auto& [child, T] : T_base_child)
    transforms.push_back({{"header", header(stamp, "base_link")},
                          {"child_frame_id", child},
                          {"transform", {{"translation", vector3(T.translation())}, {"rotation", quaternion(T.linear())}}}});
  return {{"transforms", transforms}};
}

}  // namespace tslam::test::ros2
