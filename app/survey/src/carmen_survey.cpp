#include "tslam/app/carmen_survey.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>

#include "tslam/geometry/rotation.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/map_image.hpp"
#include "tslam/hal/carmen/carmen_source.hpp"

namespace tslam::app {

namespace {

using geometry::kRadToDeg;

// The log's odometry at a time: the scan line's own (FLASER odom_x/y/theta,
// ROBOTLASER robot pose), else ODOM lines interpolated, else the nearest one.
Eigen::Isometry3d odometryAt(const hal::carmen::LogContents& log, const hal::carmen::LaserRecord& record) {
  if (record.odom_robot) return hal::carmen::toIsometry(*record.odom_robot);
  const auto& odom = log.odometry;
  if (odom.empty()) return Eigen::Isometry3d::Identity();
  const auto after = std::lower_bound(odom.begin(), odom.end(), record.stamp,
                                      [](const hal::carmen::OdometryRecord& r, hal::Time t) { return r.stamp < t; });
  if (after == odom.begin()) return hal::carmen::toIsometry(after->odom_robot);
  if (after == odom.end()) return hal::carmen::toIsometry(odom.back().odom_robot);
  const auto before = std::prev(after);
  const double span = hal::toSeconds(after->stamp - before->stamp);
  const double fraction = span > 0 ? hal::toSeconds(record.stamp - before->stamp) / span : 0.0;
  return eval::interpolate(hal::carmen::toIsometry(before->odom_robot), hal::carmen::toIsometry(after->odom_robot),
                           fraction);
}

// The scans the pipeline saw (the source's laser, in replay-stamp order) and
// each one's stamp as logged, which the output trajectory is written at.
struct ReplayedScans {
  std::vector<OdometryScan> scans;
  std::vector<hal::Time> logged_stamps;
};

ReplayedScans scansOf(const hal::carmen::LogContents& log, const hal::carmen::CarmenSourceConfig& config) {
  std::vector<const hal::carmen::LaserRecord*> records;
  for (const auto& record : log.lasers)
    if (record.slot == config.laser) records.push_back(&record);
  std::stable_sort(records.begin(), records.end(), [](const auto* a, const auto* b) { return a->stamp < b->stamp; });
  // Equal stamps: the source serves both, the pipeline makes at most one a keyframe; keep the first.
  records.erase(
      std::unique(records.begin(), records.end(), [](const auto* a, const auto* b) { return a->stamp == b->stamp; }),
      records.end());
  ReplayedScans out;
  for (const auto* record : records) {
    out.scans.push_back({hal::carmen::toLidarScan(*record, config), odometryAt(log, *record)});
    out.logged_stamps.push_back(record->logged_stamp);
  }
  return out;
}

// Every scan's pose at its logged stamp (what relation files refer to), in
// stamp order; a scan logged at the same stamp as an earlier one has no pose
// of its own there and is left out (counted).
eval::Trajectory atLoggedStamps(const std::vector<PlacedScan>& placed, const std::vector<hal::Time>& logged_stamps,
                                std::size_t* duplicates) {
  eval::Trajectory trajectory;
  for (std::size_t i = 0; i < placed.size(); ++i) trajectory.push_back({logged_stamps[i], placed[i].T_world_robot});
  std::stable_sort(trajectory.begin(), trajectory.end(),
                   [](const eval::StampedPose& a, const eval::StampedPose& b) { return a.stamp < b.stamp; });
  const auto end =
      std::unique(trajectory.begin(), trajectory.end(),
                  [](const eval::StampedPose& a, const eval::StampedPose& b) { return a.stamp == b.stamp; });
  *duplicates = static_cast<std::size_t>(trajectory.end() - end);
  trajectory.erase(end, trajectory.end());
  return trajectory;
}

ScanPlacementConfig placementConfig(const Config& config, const Eigen::Isometry3d& T_robot_laser) {
  ScanPlacementConfig c;
  c.registration = config.registration;
  const auto& ft = config.pipeline.fault_tolerance;
  c.registration.sampling.near_m = ft.range_filter ? ft.near_m : 0.0;
  c.registration.sampling.far_m = ft.range_filter ? ft.far_m : std::numeric_limits<double>::infinity();
  c.T_robot_sensor = T_robot_laser;
  c.min_fitness = ft.min_fitness;
  c.max_disagreement_m = ft.max_ekf_disagreement_m;
  c.max_disagreement_deg = ft.max_ekf_disagreement_deg;
  return c;
}

void writeMap(const std::filesystem::path& path, const std::vector<OdometryScan>& scans,
              const std::vector<Eigen::Isometry3d>& T_world_robot, const Eigen::Isometry3d& T_robot_laser) {
  MapImageBuilder builder;
  for (std::size_t i = 0; i < scans.size(); ++i) builder.addScan(T_world_robot[i] * T_robot_laser, scans[i].scan);
  writeMapImage(path, builder.render());
}

void writeCarmenReport(const std::filesystem::path& path, const hal::carmen::CarmenSource& source,
                       const CarmenOutputs& outputs) {
  const auto& log = source.log();
  nlohmann::json j;
  j["log"] = log.path.string();
  j["lines"] = log.lines;
  j["scans"] = source.scanCount();
  j["odometry_poses"] = source.odometryCount();
  j["odometry_from_laser_lines"] = source.odometryFromLaserLines();
  j["extrinsic_mismatches"] = source.extrinsicMismatches();
  j["no_return_readings"] = source.noReturnReadings();
  j["laser_readings"] = source.laserReadings();
  if (const auto maximum = source.maximumRangeFromLog()) j["maximum_range_from_log_m"] = *maximum;
  j["reordered_lines"] = source.reorderedLines();
  const auto& retimed = source.retiming();
  j["retiming"] = {{"window_lines", retimed.window_lines},
                   {"lines", retimed.lines},
                   {"shifted_over_50ms", retimed.shifted_over_50ms},
                   {"max_shift_s", retimed.max_shift_s}};
  j["truncated"] = log.truncated;
  j["bad_lines"] = nlohmann::json::array();
  for (const auto& bad : log.bad_lines) j["bad_lines"].push_back({{"line", bad.line}, {"reason", bad.reason}});
  const Eigen::Isometry3d& T = source.T_robot_laser();
  j["T_robot_laser"] = {{"x", T.translation().x()},
                        {"y", T.translation().y()},
                        {"yaw_deg", geometry::yawOf(T.linear()) * kRadToDeg}};
  const ScanPlacementStats& placed = outputs.scans;
  j["scan_poses"] = {{"keyframes", placed.keyframes},
                     {"matched", placed.matched},
                     {"odometry", placed.odometry},
                     {"outside_keyframes", placed.outside},
                     {"same_logged_stamp", outputs.scans_at_duplicate_stamp}};
  std::ofstream out(path);
  out << std::setw(2) << j << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// A log the pipeline cannot run on is an error, not an empty run.
// A bursty logger writes a few lines out of order (intel: 631 of 13,630
// laser lines stamped before the line above them); a log whose stamps run
// backwards, repeat or are shuffled would replay as a scrambled or empty
// survey and still "succeed".
void requireForwardStamps(const hal::carmen::LogContents& log) {
  constexpr double kMaxNotForward = 0.25;
  std::size_t steps = 0, not_forward = 0;
  for (std::size_t i = 1; i < log.lasers.size(); ++i, ++steps)
    if (log.lasers[i].logged_stamp <= log.lasers[i - 1].logged_stamp) ++not_forward;
  if (steps > 0 && static_cast<double>(not_forward) > kMaxNotForward * static_cast<double>(steps))
    throw hal::carmen::CarmenLogError(
        log.path.string() + ": the laser stamps do not run forward: " + std::to_string(not_forward) + " of " +
        std::to_string(steps) + " laser lines are stamped at or before the line above them (reversed, repeated or " +
        "shuffled stamps); at most 25% may be");
}

void requireReplayable(const hal::carmen::CarmenSource& source) {
  const auto& log = source.log();
  const std::string truncated = log.truncated ? " (" + log.bad_lines.back().reason + ")" : "";
  if (source.scanCount() == 0)
    throw hal::carmen::CarmenLogError(log.path.string() +
                                      ": no front laser scans (FLASER, ROBOTLASER1, RAWLASER1) in " +
                                      std::to_string(log.lines) + " lines" + truncated);
  if (source.odometryCount() < 2)
    throw hal::carmen::CarmenLogError(log.path.string() + ": no odometry (ODOM lines, or odometry in the laser lines)" +
                                      truncated);
  requireForwardStamps(log);
}

// "dropped 68313 of 2453580 laser readings as no return (at the scan's
// maximum range: 81.83 m, the log's largest reading)".
std::string noReturnNote(const hal::carmen::CarmenSource& source) {
  std::ostringstream o;
  o << "dropped " << source.noReturnReadings() << " of " << source.laserReadings()
    << " laser readings as no return (at the scan's maximum range";
  if (const auto maximum = source.maximumRangeFromLog())
    o << ": " << std::fixed << std::setprecision(2) << *maximum << " m, the log's largest reading";
  o << ")";
  return o.str();
}

}  // namespace

// The planar profile (app/config/profiles/planar.yaml) with the laser's
// extrinsic from the log itself.
Config planarDefaults(Config config, const Eigen::Isometry3d& T_robot_laser) {
  Config planar = withProfile("planar", std::move(config));
  planar.pipeline.lidar_extrinsic = toExtrinsic(T_robot_laser);
  return planar;
}

SurveySummary runCarmenSurvey(const Config& config, const std::filesystem::path& log, const SurveyOptions& options,
                              const CarmenReplayOptions& replay, CarmenOutputs* outputs) {
  // The odometry embedded in the scan lines is the robot's pose at the scan's
  // own time; ODOM lines are a separate stream whose stamps come from another
  // process. The scan lines' odometry is used whenever they carry it.
  hal::carmen::LogContents contents = hal::carmen::readLog(log);
  hal::carmen::CarmenSourceConfig source_config;
  source_config.retime_window_lines = replay.retime_window_lines;
  const bool lines_have_odometry =
      std::any_of(contents.lasers.begin(), contents.lasers.end(),
                  [&](const hal::carmen::LaserRecord& r) { return r.slot == source_config.laser && r.odom_robot; });
  if (lines_have_odometry) source_config.odometry = hal::carmen::CarmenSourceConfig::Odometry::laser_lines;
  hal::carmen::CarmenSource source(std::move(contents), source_config);
  requireReplayable(source);
  Config planar = planarDefaults(config, source.T_robot_laser());
  if (!replay.config_file.empty()) {
    planar = loadConfig(replay.config_file, std::move(planar));
    planar.run = config.run;  // with the command line's overrides, which the file does not know
    planar.sim = config.sim;
  }
  SurveyInput input;
  input.name = log.string();
  input.source = &source;
  input.notes.push_back(noReturnNote(source));
  if (!source.log().lasers.empty())
    input.expected_duration_s = hal::toSeconds(source.log().lasers.back().stamp - source.log().lasers.front().stamp);
  SurveySummary summary = runSurvey(planar, input, options);

  CarmenOutputs out;
  out.trajectory = options.out_dir / "trajectory_ggo.tum";
  out.keyframe_trajectory = options.out_dir / "trajectory_ggo_keyframes.tum";
  out.map_image = options.out_dir / "map.png";
  out.odometry_map_image = options.out_dir / "map_odometry.png";
  const eval::Trajectory keyframes = eval::readTumTrajectory(out.trajectory);
  const ReplayedScans replayed = scansOf(source.log(), source_config);
  const std::vector<OdometryScan>& scans = replayed.scans;
  if (!keyframes.empty()) {
    eval::writeTumTrajectory(out.keyframe_trajectory, keyframes);
    const auto placed = placeScans(scans, keyframes, placementConfig(planar, source.T_robot_laser()), &out.scans);
    std::vector<Eigen::Isometry3d> T_world_robot, T_world_robot_odometry;
    // Raw odometry drawn from the first keyframe on, for comparison.
    std::size_t first = 0;
    while (placed[first].placement != ScanPlacement::keyframe) ++first;
    const Eigen::Isometry3d T_world_odom = placed[first].T_world_robot * scans[first].T_odom_robot.inverse();
    for (std::size_t i = 0; i < placed.size(); ++i) {
      T_world_robot.push_back(placed[i].T_world_robot);
      T_world_robot_odometry.push_back(T_world_odom * scans[i].T_odom_robot);
    }
    eval::writeTumTrajectory(out.trajectory,
                             atLoggedStamps(placed, replayed.logged_stamps, &out.scans_at_duplicate_stamp));
    writeMap(out.map_image, scans, T_world_robot, source.T_robot_laser());
    writeMap(out.odometry_map_image, scans, T_world_robot_odometry, source.T_robot_laser());
  }
  writeCarmenReport(options.out_dir / "carmen.json", source, out);
  if (outputs) *outputs = out;
  return summary;
}

}  // namespace tslam::app
