#include "tslam/app/resume.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <vector>

#include "tslam/app/evaluation.hpp"

namespace tslam::app {

namespace fs = std::filesystem;

namespace {

// What a segment leaves in the run folder (the simulator's sim/ stays: it is the same world).
const std::vector<std::string> kSegmentOutputs{"trajectory_ekf.tum", "trajectory_sms.tum", "trajectory_ggo.tum",
                                               "graph.g2o",          "keyframes.csv",      "radiation_readings.csv",
                                               "summary.json",       "config.yaml",        "keyframes",
                                               "self_test.json",     "resume.json"};

template <class T>
T field(const nlohmann::json& j, const char* key, const fs::path& path) {
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw CheckpointError(path.string() + ": field '" + key + "': " + e.what());
  }
}

}  // namespace

fs::path checkpointPath(const fs::path& out_dir) { return out_dir / "resume.json"; }

void writeCheckpoint(const fs::path& path, const Checkpoint& c) {
  const Eigen::Quaterniond q(c.T_world_robot.rotation());
  const Eigen::Vector3d t = c.T_world_robot.translation();
  nlohmann::json j;
  j["segment"] = c.segment;
  j["stamp_ns"] = c.stamp.time_since_epoch().count();
  j["T_world_robot"] = {{"x", t.x()},  {"y", t.y()},  {"z", t.z()}, {"qw", q.w()},
                        {"qx", q.x()}, {"qy", q.y()}, {"qz", q.z()}};
  j["keyframes"] = c.keyframes;
  j["distance_m"] = c.distance_m;
  j["last_door"] = c.last_door;
  j["odometry_scale"] = {{"graph_m", c.odometry_scale.graph_m}, {"odometry_m", c.odometry_scale.odometry_m}};
  j["complete"] = c.complete;
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << std::setprecision(17) << std::setw(2) << j << "\n";
    if (!out) throw CheckpointError("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

std::optional<Checkpoint> readCheckpoint(const fs::path& path) {
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw CheckpointError(path.string() + ": not JSON: " + e.what());
  }
  Checkpoint c;
  c.segment = field<int>(j, "segment", path);
  c.stamp = hal::Time(hal::Duration(field<std::int64_t>(j, "stamp_ns", path)));
  const auto pose = field<nlohmann::json>(j, "T_world_robot", path);
  const auto value = [&](const char* key) { return field<double>(pose, key, path); };
  Eigen::Quaterniond q(value("qw"), value("qx"), value("qy"), value("qz"));
  if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-6)
    throw CheckpointError(path.string() + ": field 'T_world_robot': quaternion of norm " + std::to_string(q.norm()));
  c.T_world_robot = Eigen::Isometry3d::Identity();
  c.T_world_robot.linear() = q.normalized().toRotationMatrix();
  c.T_world_robot.translation() = Eigen::Vector3d(value("x"), value("y"), value("z"));
  if (!c.T_world_robot.translation().allFinite())
    throw CheckpointError(path.string() + ": field 'T_world_robot': position is not finite");
  c.keyframes = field<std::size_t>(j, "keyframes", path);
  c.distance_m = field<double>(j, "distance_m", path);
  c.last_door = field<std::string>(j, "last_door", path);
  // A checkpoint from before the scale was kept has none: the segment starts at 1, as it did then.
  if (j.contains("odometry_scale")) {
    const auto scale = field<nlohmann::json>(j, "odometry_scale", path);
    c.odometry_scale = {field<double>(scale, "graph_m", path), field<double>(scale, "odometry_m", path)};
    if (!std::isfinite(c.odometry_scale.graph_m) || !std::isfinite(c.odometry_scale.odometry_m) ||
        c.odometry_scale.graph_m < 0.0 || c.odometry_scale.odometry_m < 0.0)
      throw CheckpointError(path.string() + ": field 'odometry_scale': path sums must be finite and >= 0");
  }
  c.complete = field<bool>(j, "complete", path);
  return c;
}

std::optional<Checkpoint> prepareResume(const fs::path& out_dir) {
  auto checkpoint = readCheckpoint(checkpointPath(out_dir));
  if (!checkpoint || checkpoint->complete) return std::nullopt;
  const fs::path segment_dir = out_dir / "segments" / std::to_string(checkpoint->segment);
  fs::create_directories(segment_dir);
  for (const auto& name : kSegmentOutputs)
    if (fs::exists(out_dir / name)) fs::rename(out_dir / name, segment_dir / name);
  return checkpoint;
}

void writeSurveyTrajectory(const fs::path& out_dir) {
  const fs::path segments = out_dir / "segments";
  if (!fs::is_directory(segments)) return;
  std::vector<int> numbers;
  for (const auto& entry : fs::directory_iterator(segments)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && !name.empty() && std::all_of(name.begin(), name.end(), ::isdigit))
      numbers.push_back(std::stoi(name));
  }
  std::sort(numbers.begin(), numbers.end());
  eval::Trajectory survey;
  // An interrupted segment counts up to its checkpoint: the next one starts
  // there. A segment whose clock started again (live devices stamp with
  // CLOCK_MONOTONIC, which a reboot resets) is shifted to follow the previous one.
  const auto append = [&survey](const fs::path& tum, std::optional<hal::Time> until) {
    if (!fs::exists(tum)) return;
    const auto poses = eval::readTumTrajectory(tum);
    if (poses.empty()) return;
    hal::Duration shift{};
    if (!survey.empty() && poses.front().stamp <= survey.back().stamp)
      shift = survey.back().stamp - poses.front().stamp + std::chrono::milliseconds(1);
    for (const auto& pose : poses)
      if (!until || pose.stamp <= *until) survey.push_back({pose.stamp + shift, pose.T_world_robot});
  };
  for (const int n : numbers) {
    const fs::path dir = segments / std::to_string(n);
    const auto checkpoint = readCheckpoint(checkpointPath(dir));
    append(dir / "trajectory_ggo.tum", checkpoint ? std::optional(checkpoint->stamp) : std::nullopt);
  }
  append(out_dir / "trajectory_ggo.tum", std::nullopt);
  eval::writeTumTrajectory(out_dir / "trajectory_ggo_survey.tum", survey);
}

}  // namespace tslam::app
