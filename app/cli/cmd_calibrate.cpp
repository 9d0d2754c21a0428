// tunnelslam calibrate handeye | tracker: the sensor-to-robot extrinsic,
// printed as the pipeline's YAML block with the report as comments above it;
// (tunnelslam bench calibration is cmd_bench_calibration.cpp).
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>

#include "tslam/geometry/rotation.hpp"
#include "calibrate_cli.hpp"
#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/app/sensor_motion.hpp"
#include "tslam/estimation/calibration/hand_eye.hpp"
#include "tslam/estimation/calibration/motion_pairs.hpp"
#include "tslam/estimation/calibration/synthetic_tracker.hpp"
#include "tslam/estimation/calibration/tracker_model.hpp"
#include "tslam/geometry/lie.hpp"
#include "tslam/hal/sim/simulator.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app::cli {

namespace {

namespace cal = tslam::estimation::calibration;
namespace r = tslam::registration;
namespace fs = std::filesystem;

using geometry::kDegToRad;

// ---- the YAML block and the report ----

// Z-Y-X (yaw, pitch, roll), degrees, as ExtrinsicConfig.
Eigen::Vector3d rpyDeg(const Eigen::Matrix3d& R) { return geometry::rpyFromRotation(R) / kDegToRad; }

std::string extrinsicYaml(const std::string& sensor, const Eigen::Isometry3d& T_robot_sensor) {
  const Eigen::Vector3d t = T_robot_sensor.translation();
  const Eigen::Vector3d rpy = rpyDeg(T_robot_sensor.linear());
  std::ostringstream out;
  out << std::fixed << "pipeline:\n  " << sensor << "_extrinsic:\n"
      << std::setprecision(5) << "    xyz_m: [" << t.x() << ", " << t.y() << ", " << t.z() << "]\n"
      << std::setprecision(4) << "    rpy_deg: [" << rpy.x() << ", " << rpy.y() << ", " << rpy.z() << "]\n";
  return out.str();
}

}  // namespace

Config loadOrDefault(const std::string& path) { return path.empty() ? Config{} : loadConfig(path); }

std::string describePose(const Eigen::Isometry3d& T) {
  std::ostringstream out;
  const Eigen::Vector3d rpy = rpyDeg(T.linear());
  out << std::fixed << std::setprecision(4) << "xyz " << T.translation().x() << " " << T.translation().y() << " "
      << T.translation().z() << " m, rpy " << std::setprecision(3) << rpy.x() << " " << rpy.y() << " " << rpy.z()
      << " deg";
  return out.str();
}

namespace {

void emit(const std::string& text, const std::string& out_path) {
  std::cout << text;
  if (out_path.empty()) return;
  std::ofstream out(out_path);
  if (!(out << text)) throw CommandFailure(out_path + ": cannot write");
}

const ExtrinsicConfig& configuredExtrinsic(const Config& config, const std::string& sensor) {
  return sensor == "camera" ? config.pipeline.camera_extrinsic : config.pipeline.lidar_extrinsic;
}


// ---- hand-eye: frames, pairs, sensor motions ----

// A sensor sample (cloud or pose) with the reference robot pose at its stamp.
struct Frame {
  hal::Time stamp{};
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
  fs::path cloud;                                                  // clouds input
  std::optional<Eigen::Isometry3d> T_world_sensor = std::nullopt;  // sensor-poses input
};

std::optional<hal::Time> stampFromName(const fs::path& file) {
  const std::string stem = file.stem().string();
  double seconds = 0.0;
  const auto [end, ec] = std::from_chars(stem.data(), stem.data() + stem.size(), seconds);
  if (ec != std::errc() || end != stem.data() + stem.size() || !std::isfinite(seconds)) return std::nullopt;
  return hal::timeFromSeconds(seconds);
}

// Cloud files (PLY, PCD, KITTI .bin) named by their stamp in seconds.
std::vector<std::pair<hal::Time, fs::path>> listClouds(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw CommandFailure(dir.string() + ": not a folder of clouds");
  std::vector<std::pair<hal::Time, fs::path>> clouds;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".ply" && ext != ".pcd" && ext != ".bin") continue;
    const auto stamp = stampFromName(entry.path());
    if (!stamp)
      throw CommandFailure(entry.path().string() + ": the file name is not a stamp in seconds (e.g. 12.300.ply)");
    clouds.emplace_back(*stamp, entry.path());
  }
  std::sort(clouds.begin(), clouds.end());
  if (clouds.empty()) throw CommandFailure(dir.string() + ": no .ply, .pcd or .bin clouds");
  return clouds;
}

std::string span(hal::Time first, hal::Time last) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "[" << hal::toSeconds(first) << ", " << hal::toSeconds(last) << "] s";
  return out.str();
}

// Attaches the reference pose to each stamp; stamps outside the reference
// are dropped; none left is an error naming both spans.
template <typename Sample, typename MakeFrame>
std::vector<Frame> withReference(const eval::Trajectory& reference, const std::vector<Sample>& samples,
                                 const std::string& what, MakeFrame make) {
  eval::LookupOptions lookup;
  lookup.max_time_difference_s = 0.005;
  std::vector<Frame> frames;
  for (const Sample& s : samples)
    if (const auto T_world_robot = eval::poseAt(reference, s.first, lookup)) frames.push_back(make(s, *T_world_robot));
  if (frames.size() < 2)
    throw CommandFailure("timestamps do not overlap: the reference covers " +
                         span(reference.front().stamp, reference.back().stamp) + ", the " + what + " " +
                         span(samples.front().first, samples.back().first) + " (" + std::to_string(frames.size()) +
                         " of " + std::to_string(samples.size()) + " have a reference pose)");
  return frames;
}

eval::Trajectory readTrajectory(const std::string& path) {
  try {
    eval::Trajectory t = eval::readTumTrajectory(path);
    if (t.size() < 2) throw CommandFailure(path + ": fewer than 2 poses");
    return t;
  } catch (const eval::EvaluationError& e) {
    throw CommandFailure(e.what());
  }
}

r::PointCloud readCloudFile(const fs::path& path) {
  try {
    return r::readCloud(path).cloud;
  } catch (const r::CloudFileError& e) {
    throw CommandFailure(e.what());
  }
}

std::vector<cal::MotionPair> cloudPairs(const std::vector<Frame>& frames, const cal::PairGap& gap, int merge,
                                        const CloudMotion& motion, const Eigen::Isometry3d& M0) {
  std::vector<cal::MotionPair> pairs;
  SweepPairer pairer(&motion, M0, gap, merge);
  for (const Frame& f : frames)
    if (auto pair = pairer.add(f.stamp, f.T_world_robot, [&f] { return readCloudFile(f.cloud); }))
      pairs.push_back(*pair);
  return pairs;
}

std::vector<cal::MotionPair> posePairs(const std::vector<Frame>& frames, const cal::PairGap& gap) {
  std::vector<Eigen::Isometry3d> T_world_robot;
  for (const Frame& f : frames) T_world_robot.push_back(f.T_world_robot);
  std::vector<cal::MotionPair> pairs;
  for (const auto& [i, j] : cal::pairByMotion(T_world_robot, gap)) {
    cal::MotionPair p =
        cal::referenceMotion(frames[i].stamp, frames[i].T_world_robot, frames[j].stamp, frames[j].T_world_robot);
    p.T_sensor0_sensor1 = frames[i].T_world_sensor->inverse() * *frames[j].T_world_sensor;
    pairs.push_back(p);
  }
  return pairs;
}

struct HandEyeOptions {
  std::string reference, clouds, sensor_poses, sensor = "lidar", config, out, kernel = "huber";
  cal::PairGap gap;
  int merge = 8;   // sweeps merged into each matched cloud
  int passes = 4;  // at most, the first with single sweeps
  CalibrationMatching matching;
  double voxel_m = -1.0;  // < 0: as configured
  double min_fitness = 0.3;
  cal::HandEyeConfig solver;
};

}  // namespace

cal::RobustKernel kernelNamed(const std::string& name) {
  if (name == "none") return cal::RobustKernel::none;
  if (name == "cauchy") return cal::RobustKernel::cauchy;
  return cal::RobustKernel::huber;
}

namespace {

std::string handEyeReport(const cal::HandEyeResult& result, const std::vector<cal::MotionPair>& pairs,
                          const Eigen::Isometry3d& M0) {
  std::ostringstream out;
  out << std::fixed;
  out << "# tunnelslam calibrate handeye: " << result.residuals.size() << " pairs used, " << result.rejected.size()
      << " rejected of " << pairs.size() << "\n";
  std::map<std::string, std::size_t> reasons;
  for (const auto& rej : result.rejected) reasons[rej.reason.substr(0, rej.reason.find(" ("))]++;
  for (const auto& [reason, count] : reasons) out << "#   rejected " << count << ": " << reason << "\n";
  out << "# configured:  " << describePose(M0) << "\n";
  out << "# closed form: " << describePose(result.T_robot_sensor_closed_form) << "\n";
  out << "# refined:     " << describePose(result.T_robot_sensor) << " (" << result.iterations << " iterations)\n";
  out << std::setprecision(2) << "# residuals: rms " << result.rms_translation_m * 1e3 << " mm, "
      << std::setprecision(3) << result.rms_rotation_deg << " deg; " << result.outliers
      << " outlier pair(s); variance factor " << result.variance_factor << "\n";
  const Eigen::Matrix<double, 6, 1> sd = result.covariance.diagonal().cwiseSqrt();
  out << std::setprecision(2) << "# standard deviation: x " << sd[0] * 1e3 << " y " << sd[1] * 1e3 << " z "
      << sd[2] * 1e3 << " mm; about x " << std::setprecision(3) << sd[3] / kDegToRad << " y " << sd[4] / kDegToRad
      << " z " << sd[5] / kDegToRad << " deg\n";
  if (result.single_rotation_axis) out << "# every rotation is about one axis (planar driving)\n";
  for (const auto& u : result.unexcited)
    out << std::setprecision(3) << "# NOT EXCITED by the motions: " << u.description << " (the data alone: sigma "
        << u.predicted_sigma << "); kept the configured value\n";
  return out.str();
}

void runHandEye(const HandEyeOptions& o) {
  if (o.clouds.empty() == o.sensor_poses.empty())
    throw CommandFailure("give exactly one of --clouds and --sensor-poses", kUsage);
  Config config = loadOrDefault(o.config);
  const Eigen::Isometry3d M0 = toIsometry(configuredExtrinsic(config, o.sensor));
  const eval::Trajectory reference = readTrajectory(o.reference);
  cal::HandEyeConfig solver = o.solver;
  solver.kernel = kernelNamed(o.kernel);
  std::vector<cal::MotionPair> pairs;
  try {
    if (!o.clouds.empty()) {
      const auto frames = withReference(reference, listClouds(o.clouds), "clouds", [](const auto& s, const auto& T) {
        return Frame{s.first, T, s.second, std::nullopt};
      });
      if (o.voxel_m >= 0.0) config.registration.sampling.voxel_m = o.voxel_m;
      o.matching.applyTo(config.registration);
      const CloudMotion motion(config.registration, o.min_fitness);
      pairs = mergedPairs(
          [&](int merge, const Eigen::Isometry3d& M) { return cloudPairs(frames, o.gap, merge, motion, M); }, o.merge,
          o.passes, M0, solver);
    } else {
      const eval::Trajectory sensor = readTrajectory(o.sensor_poses);
      std::vector<std::pair<hal::Time, Eigen::Isometry3d>> samples;
      for (const auto& p : sensor) samples.emplace_back(p.stamp, p.T_world_robot);
      const auto frames = withReference(reference, samples, "sensor poses", [](const auto& s, const auto& T) {
        return Frame{s.first, T, {}, s.second};
      });
      pairs = posePairs(frames, o.gap);
    }
    const cal::HandEyeResult result = cal::calibrateHandEye(pairs, M0, solver);
    emit(handEyeReport(result, pairs, M0) + extrinsicYaml(o.sensor, result.T_robot_sensor), o.out);
  } catch (const cal::CalibrationError& e) {
    throw CommandFailure(std::string("hand-eye calibration: ") + e.what() + " (" + std::to_string(pairs.size()) +
                         " pairs formed)");
  }
}

// ---- tracker model ----

struct TrackerOptions {
  std::string points, sensor = "lidar", out;
  bool millimetres = false;
  cal::TrackerModelConfig model;
};

// label,x,y,z per line; '#' comments and a header line allowed.
std::vector<cal::LabelledPoint> readLabelledPoints(const std::string& path, double scale) {
  std::ifstream in(path);
  if (!in) throw CommandFailure(path + ": cannot open");
  std::vector<cal::LabelledPoint> points;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#' || line.rfind("label", 0) == 0) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    cal::LabelledPoint p;
    p.line = number;
    std::string extra;
    if (!(fields >> p.label >> p.p_tracker.x() >> p.p_tracker.y() >> p.p_tracker.z()) || (fields >> extra))
      throw CommandFailure(path + ":" + std::to_string(number) + ": expected label,x,y,z");
    p.p_tracker *= scale;
    points.push_back(p);
  }
  if (points.empty()) throw CommandFailure(path + ": no points");
  return points;
}

void runTracker(const TrackerOptions& o) {
  const auto points = readLabelledPoints(o.points, o.millimetres ? 1e-3 : 1.0);
  cal::TrackerModelResult result;
  try {
    result = cal::calibrateFromTrackerModel(points, o.model);
  } catch (const cal::CalibrationError& e) {
    throw CommandFailure(o.points + ": " + e.what());
  }
  std::ostringstream report;
  report << std::fixed << std::setprecision(3) << "# tunnelslam calibrate tracker: " << points.size() << " points\n";
  for (const auto& f : result.features) {
    report << "#   " << std::left << std::setw(14) << f.label << std::right << " " << std::setw(3) << f.points
           << " points, rms " << f.rms_m * 1e3 << " mm, max " << f.max_m * 1e3 << " mm";
    if (f.radius_m > 0.0) report << ", radius " << f.radius_m * 1e3 << " mm";
    report << "\n";
  }
  report << "# T_tracker_robot:  " << describePose(result.T_tracker_robot) << "\n";
  report << "# T_tracker_sensor: " << describePose(result.T_tracker_sensor) << "\n";
  emit(report.str() + extrinsicYaml(o.sensor, result.T_robot_sensor), o.out);
}

}  // namespace

void addMatchingOptions(CLI::App& cmd, CalibrationMatching& m) {
  cmd.add_option("--normals-k", m.normals_k, "normals over this many neighbours (overrides the configuration)")
      ->check(CLI::Range(3, 200));
  cmd.add_option("--min-planarity", m.min_planarity, "match only targets at least this planar (overrides it)")
      ->check(CLI::Range(0.0, 1.0));
}

void addCalibrateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "sensor-to-robot extrinsic: hand-eye least squares or a tracker model");
  cmd->require_subcommand(1);

  auto he = std::make_shared<HandEyeOptions>();
  auto* h = cmd->add_subcommand("handeye", "solve Tr * M = M * Ts over motion pairs; prints the extrinsic YAML block");
  h->add_option("--reference", he->reference, "reference robot poses (TUM: t tx ty tz qx qy qz qw)")->required();
  h->add_option("--clouds", he->clouds, "folder of sensor clouds named by stamp in seconds (12.300.ply)")
      ->type_name("DIR");
  h->add_option("--sensor-poses", he->sensor_poses, "sensor poses instead of clouds (TUM)")->type_name("FILE");
  h->add_option("--sensor", he->sensor, "which extrinsic: lidar | camera")->check(CLI::IsMember({"lidar", "camera"}));
  h->add_option("--config", he->config, "configuration: the current extrinsic and the registration section");
  h->add_option("--min-pair-m", he->gap.min_m, "a pair spans at least this much reference motion...")->check(kPositive);
  h->add_option("--min-pair-deg", he->gap.min_deg, "...or this much rotation")->check(kPositive);
  h->add_option("--merge", he->merge,
                "clouds merged into each match target (the pair's first cloud and the ones before it)")
      ->check(CLI::Range(1, 100));
  h->add_option("--passes", he->passes, "at most this many passes: single clouds, then merged through the estimate")
      ->check(CLI::Range(1, 10));
  addMatchingOptions(*h, he->matching);
  h->add_option("--voxel", he->voxel_m, "cloud voxel size, metres (overrides registration.sampling.voxel_m)")
      ->check(kNonNegative);
  h->add_option("--min-fitness", he->min_fitness, "matches below this fitness are rejected")
      ->check(CLI::Range(0.0, 1.0));
  h->add_option("--pair-sigma-m", he->solver.pair_sigma_m, "expected translation error of one pair")->check(kPositive);
  h->add_option("--pair-sigma-deg", he->solver.pair_sigma_deg, "expected rotation error of one pair")->check(kPositive);
  h->add_option("--kernel", he->kernel, "robust kernel: huber | cauchy | none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  h->add_option("--min-pairs", he->solver.min_pairs, "usable pairs needed")->check(kPositive);
  h->add_option("--out", he->out, "also write the output to this file")
      ->check(kOutputPath);
  h->callback([he] { runHandEye(*he); });

  auto tr = std::make_shared<TrackerOptions>();
  auto* t =
      cmd->add_subcommand("tracker", "fit the labelled tracker points (docs/calibration.md); prints the YAML block");
  t->add_option("POINTS", tr->points, "CSV: label,x,y,z in the tracker frame")->required();
  t->add_option("--sensor", tr->sensor, "which extrinsic: lidar | camera")->check(CLI::IsMember({"lidar", "camera"}));
  t->add_flag("--millimetres", tr->millimetres, "coordinates are in millimetres (default metres)");
  t->add_option("--robot-origin-offset", tr->model.robot.origin_offset_m,
                "robot origin = circle centre + this along robot z, metres");
  t->add_option("--robot-radius", tr->model.robot.circle_radius_m, "expected robot circle radius, metres (check)");
  t->add_option("--sensor-origin-offset", tr->model.sensor.origin_offset_m,
                "sensor origin = circle centre + this along sensor z, metres");
  t->add_option("--sensor-radius", tr->model.sensor.circle_radius_m, "expected sensor circle radius, metres (check)");
  t->add_option("--max-rms", tr->model.max_fit_rms_m, "a feature fitting worse than this is an error, metres")
      ->check(kPositive);
  t->add_option("--out", tr->out, "also write the output to this file")
      ->check(kOutputPath);
  t->callback([tr] { runTracker(*tr); });
}

}  // namespace tslam::app::cli
