#include "tslam/hal/carmen/carmen_source.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tslam::hal::carmen {

namespace {

bool isChosenLaser(const LaserRecord& record, const CarmenSourceConfig& config) { return record.slot == config.laser; }

std::optional<double> paramNumber(const LogContents& log, const std::string& name) {
  const auto it = log.params.find(name);
  if (it == log.params.end()) return std::nullopt;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool differs(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d delta = a.inverse() * b;
  const double angle = Eigen::AngleAxisd(delta.linear()).angle();
  return delta.translation().norm() > 0.01 || angle > 0.5 * std::numbers::pi / 180.0;
}

}  // namespace

double noReturnRange(const LaserRecord& record, const CarmenSourceConfig& config) {
  return std::min(config.no_return_range_m, record.max_range_m.value_or(config.no_return_range_m));
}

bool isNoReturn(double range_m, double no_return_range_m) { return range_m >= no_return_range_m - 1e-3; }

std::map<LaserSlot, double> fillMaximumRangeFromLog(LogContents& log) {
  std::map<LaserSlot, double> maximum;
  for (const auto& record : log.lasers) {
    if (record.max_range_m || record.ranges_m.empty()) continue;
    const double largest = *std::max_element(record.ranges_m.begin(), record.ranges_m.end());
    auto [it, inserted] = maximum.try_emplace(record.slot, largest);
    if (!inserted) it->second = std::max(it->second, largest);
  }
  for (auto& record : log.lasers) {
    const auto it = maximum.find(record.slot);
    if (!record.max_range_m && it != maximum.end() && it->second > 0.0) record.max_range_m = it->second;
  }
  return maximum;
}

LidarScan toLidarScan(const LaserRecord& record, const CarmenSourceConfig& config) {
  const double max_range = noReturnRange(record, config);
  LidarScan scan;
  scan.stamp = record.stamp;
  scan.points.reserve(record.ranges_m.size());
  for (std::size_t i = 0; i < record.ranges_m.size(); ++i) {
    const double range = record.ranges_m[i];
    if (range <= config.min_range_m || isNoReturn(range, max_range)) continue;
    const double angle = record.start_angle_rad + static_cast<double>(i) * record.angular_resolution_rad;
    LidarPoint p;
    p.x = static_cast<float>(range * std::cos(angle));
    p.y = static_cast<float>(range * std::sin(angle));
    p.intensity = record.remissions.empty() ? 0.f : record.remissions[i];
    scan.points.push_back(p);
  }
  return scan;
}

OdometryPose toOdometryPose(const OdometryRecord& record) {
  OdometryPose pose;
  pose.stamp = record.stamp;
  pose.T_odom_robot = toIsometry(record.odom_robot);
  pose.linear_velocity_m_s = Eigen::Vector3d(record.tv_m_s, 0.0, 0.0);
  pose.angular_velocity_rad_s = Eigen::Vector3d(0.0, 0.0, record.rv_rad_s);
  pose.velocity_known = true;
  return pose;
}

std::optional<OdometryPose> toOdometryPose(const LaserRecord& record) {
  if (!record.odom_robot) return std::nullopt;
  OdometryPose pose;
  pose.stamp = record.stamp;
  pose.T_odom_robot = toIsometry(*record.odom_robot);
  if (record.velocity) {
    pose.linear_velocity_m_s = Eigen::Vector3d(record.velocity->x(), 0.0, 0.0);
    pose.angular_velocity_rad_s = Eigen::Vector3d(0.0, 0.0, record.velocity->y());
    pose.velocity_known = true;
  }
  return pose;
}

CarmenSource::CarmenSource(const std::filesystem::path& log_path, CarmenSourceConfig config)
    : CarmenSource(readLog(log_path), config) {}

CarmenSource::CarmenSource(LogContents log, CarmenSourceConfig config) : log_(std::move(log)), config_(config) {
  using Odometry = CarmenSourceConfig::Odometry;
  odometry_from_laser_ =
      config_.odometry == Odometry::laser_lines || (config_.odometry == Odometry::automatic && log_.odometry.empty());
  retiming_ = retimeInFileOrder(log_, config_.retime_window_lines);
  const auto maximum = fillMaximumRangeFromLog(log_);
  if (const auto it = maximum.find(config_.laser); it != maximum.end() && it->second > 0.0)
    maximum_from_log_m_ = it->second;
  chooseExtrinsic();
  buildEvents();
}

void CarmenSource::chooseExtrinsic() {
  std::optional<Eigen::Isometry3d> from_lines;
  for (const auto& record : log_.lasers) {
    if (!isChosenLaser(record, config_)) continue;
    const auto T = record.T_robot_laser();
    if (!T) continue;
    if (!from_lines) from_lines = *T;
    if (differs(*from_lines, *T)) ++extrinsic_mismatches_;
  }
  if (from_lines) {
    T_robot_laser_ = *from_lines;
    return;
  }
  const bool rear = config_.laser == LaserSlot::rear;
  const auto offset = paramNumber(log_, rear ? "robot_rearlaser_offset" : "robot_frontlaser_offset");
  if (offset && (config_.laser == LaserSlot::front || rear)) {
    T_robot_laser_.translation().x() = *offset;
    if (rear) T_robot_laser_.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).matrix();
  }
}

void CarmenSource::buildEvents() {
  if (!odometry_from_laser_) {
    for (std::size_t i = 0; i < log_.odometry.size(); ++i)
      events_.push_back({log_.odometry[i].stamp, Kind::odometry_line, i});
    odometry_ = log_.odometry.size();
  }
  for (std::size_t i = 0; i < log_.lasers.size(); ++i) {
    const LaserRecord& record = log_.lasers[i];
    if (!isChosenLaser(record, config_)) continue;
    if (odometry_from_laser_ && record.odom_robot) {
      events_.push_back({record.stamp, Kind::laser_odometry, i});
      ++odometry_;
    }
    events_.push_back({record.stamp, Kind::laser_scan, i});
    ++scans_;
    const double no_return_m = noReturnRange(record, config_);
    laser_readings_ += record.ranges_m.size();
    no_return_readings_ += static_cast<std::size_t>(std::count_if(
        record.ranges_m.begin(), record.ranges_m.end(), [&](float r) { return isNoReturn(r, no_return_m); }));
  }
  // Stamp order; at equal stamps odometry first, so a scan finds its pose.
  std::stable_sort(events_.begin(), events_.end(), [](const Event& a, const Event& b) {
    if (a.stamp != b.stamp) return a.stamp < b.stamp;
    return (a.kind == Kind::laser_scan) < (b.kind == Kind::laser_scan);
  });
}

SensorMessage CarmenSource::messageOf(const Event& event) const {
  switch (event.kind) {
    case Kind::odometry_line: return toOdometryPose(log_.odometry[event.index]);
    case Kind::laser_odometry: return *toOdometryPose(log_.lasers[event.index]);
    case Kind::laser_scan: break;
  }
  return toLidarScan(log_.lasers[event.index], config_);
}

std::optional<SensorMessage> CarmenSource::next() {
  if (cursor_ >= events_.size()) return std::nullopt;
  const Event& event = events_[cursor_++];
  if (event.kind == Kind::laser_scan) {
    ++delivered_scans_;
    last_scan_ = event.stamp;
  } else {
    ++delivered_odometry_;
    last_odometry_ = event.stamp;
  }
  return messageOf(event);
}

std::vector<StreamHealth> CarmenSource::health() const {
  std::uint64_t odometry_bad = 0;
  for (const auto& bad : log_.bad_lines) odometry_bad += bad.reason.rfind("ODOM", 0) == 0 ? 1 : 0;
  const std::uint64_t laser_bad = log_.bad_lines.size() - odometry_bad;
  // While replaying every stream is ok (bad lines count as garbage); at the
  // end both are disconnected with "end of log" and the last bad line.
  const bool ended = cursor_ >= events_.size();
  std::string reason = ended ? "end of log " + log_.path.string() : "";
  if (ended && !log_.bad_lines.empty())
    reason += "; " + std::to_string(log_.bad_lines.size()) + " bad lines, last at line " +
              std::to_string(log_.bad_lines.back().line) + ": " + log_.bad_lines.back().reason;
  auto make = [&](const char* stream, std::uint64_t delivered, std::optional<Time> last, std::uint64_t bad) {
    Health h;
    h.state = ended ? HealthState::disconnected : HealthState::ok;
    h.reason = reason;
    h.last_data = last;
    h.messages = delivered;
    h.garbage = bad;
    return StreamHealth{stream, h};
  };
  return {make("odometry", delivered_odometry_, last_odometry_, odometry_bad),
          make("lidar", delivered_scans_, last_scan_, laser_bad)};
}

}  // namespace tslam::hal::carmen
