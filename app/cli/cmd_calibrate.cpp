// tunnelslam calibrate handeye | tracker: the sensor-to-robot extrinsic,
// printed as the pipeline's YAML block with the report as comments above it;
// tunnelslam bench calibration: the hand-eye method on the simulator against
// its true extrinsic, as a function of the amount of motion.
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
#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_to_cloud.hpp"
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

std::string describePose(const Eigen::Isometry3d& T) {
  std::ostringstream out;
  const Eigen::Vector3d rpy = rpyDeg(T.linear());
  out << std::fixed << std::setprecision(4) << "xyz " << T.translation().x() << " " << T.translation().y() << " "
      << T.translation().z() << " m, rpy " << std::setprecision(3) << rpy.x() << " " << rpy.y() << " " << rpy.z()
      << " deg";
  return out.str();
}

void emit(const std::string& text, const std::string& out_path) {
  std::cout << text;
  if (out_path.empty()) return;
  std::ofstream out(out_path);
  if (!(out << text)) throw CommandFailure(out_path + ": cannot write");
}

const ExtrinsicConfig& configuredExtrinsic(const Config& config, const std::string& sensor) {
  return sensor == "camera" ? config.pipeline.camera_extrinsic : config.pipeline.lidar_extrinsic;
}

Config loadOrDefault(const std::string& path) { return path.empty() ? Config{} : loadConfig(path); }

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

// What the calibration's matches change in the configured registration:
// normals over more neighbours (several rings, not one ring's line) and only
// planar targets. On the simulator a ring's line normals otherwise tilt the
// matched motion (docs/calibration.md).
struct CalibrationMatching {
  int normals_k = 30;
  double min_planarity = 0.5;
  void applyTo(r::RegistrationConfig& registration) const {
    registration.normals.k_neighbours = normals_k;
    registration.icp.min_target_planarity = min_planarity;
  }
};

// The SMS between two clouds: T_sensor0_sensor1 = T_target_source with the
// later cloud as source, started from the reference motion seen through the
// extrinsic M.
class CloudMotion {
 public:
  CloudMotion(const r::RegistrationConfig& config, double min_fitness)
      : config_(config), method_(r::makeRegistration(config)), min_fitness_(min_fitness) {}

  void measure(const r::PreparedCloud& target, const r::PreparedCloud& source, const Eigen::Isometry3d& M,
               cal::MotionPair& pair) const {
    const Eigen::Isometry3d guess = M.inverse() * pair.T_robot0_robot1 * M;
    const r::RegistrationResult result = method_->align(source, target, guess);
    pair.T_sensor0_sensor1 = result.T_target_source;
    if (!result.ok()) {
      pair.sensor_valid = false;
      pair.failure = result.failure;
    } else if (result.fitness < min_fitness_) {
      pair.sensor_valid = false;
      pair.failure = "fitness " + std::to_string(result.fitness) + " below " + std::to_string(min_fitness_);
    }
  }
  r::PointCloud sample(const r::PointCloud& raw) const { return r::sampleCloud(raw, config_.sampling); }
  r::PreparedCloud prepareSampled(r::PointCloud sampled) const {
    return r::PreparedCloud::build(std::move(sampled), config_.normals);
  }
  // Sampled sweeps merged: voxels again, so the target stays as light as one sweep.
  r::PreparedCloud prepareMerged(const r::PointCloud& merged) const {
    return r::PreparedCloud::build(merged, config_.sampling, config_.normals);
  }

 private:
  r::RegistrationConfig config_;
  std::unique_ptr<r::Registration> method_;
  double min_fitness_;
};

// Consecutive sensor sweeps in (deskewed, sensor frame, each with the
// reference pose at its stamp), one motion pair out each time the reference
// has moved enough since the previous frame. Both clouds of a match merge
// the frame's sweep with the `merge - 1` sweeps before it, placed by the
// reference's motion seen through the extrinsic M: a single VLP-16 sweep's
// far rings are lines whose normals are arbitrary, and its ring pattern
// moves with the sensor; point-to-plane ICP between two single sweeps tilts
// the measured rotation axis by tenths of a degree (what the mounting's roll
// and pitch are found from) and shortens the motion. Without a CloudMotion
// only the reference side of the pairs is formed and no cloud is asked for.
class SweepPairer {
 public:
  using CloudSource = std::function<r::PointCloud()>;

  SweepPairer(const CloudMotion* motion, const Eigen::Isometry3d& M, const cal::PairGap& gap, int merge)
      : motion_(motion), M_(M), gap_(gap), merge_(static_cast<std::size_t>(std::max(merge, 1))) {}

  std::optional<cal::MotionPair> add(hal::Time stamp, const Eigen::Isometry3d& T_world_robot,
                                     const CloudSource& cloud_sensor) {
    const bool frame = !started_ || cal::movedEnough(T_world_target_.inverse() * T_world_robot, gap_);
    if (motion_ != nullptr && (frame || merge_ > 1)) {
      recent_.push_back({T_world_robot, motion_->sample(cloud_sensor())});
      if (recent_.size() > merge_) recent_.pop_front();
    }
    if (!frame) return std::nullopt;
    std::optional<r::PreparedCloud> current;
    if (motion_ != nullptr)
      current =
          recent_.size() > 1 ? motion_->prepareMerged(mergedRecent()) : motion_->prepareSampled(recent_.back().cloud);
    std::optional<cal::MotionPair> pair;
    if (started_) {
      pair = cal::referenceMotion(target_stamp_, T_world_target_, stamp, T_world_robot);
      if (motion_ != nullptr) motion_->measure(*target_, *current, M_, *pair);
    }
    target_ = std::move(current);
    started_ = true;
    target_stamp_ = stamp;
    T_world_target_ = T_world_robot;
    return pair;
  }

 private:
  struct Sweep {
    Eigen::Isometry3d T_world_robot;
    r::PointCloud cloud;  // sampled, sensor frame
  };

  // The recent sweeps in the newest one's sensor frame.
  r::PointCloud mergedRecent() const {
    const Sweep& anchor = recent_.back();
    r::PointCloud merged = anchor.cloud;
    merged.times.clear();  // per-point times are per sweep: meaningless merged
    for (std::size_t k = 0; k + 1 < recent_.size(); ++k) {
      const Eigen::Isometry3d T_robotAnchor_robotK = anchor.T_world_robot.inverse() * recent_[k].T_world_robot;
      const Eigen::Isometry3f T_anchor_k = (M_.inverse() * T_robotAnchor_robotK * M_).cast<float>();
      for (const auto& p : recent_[k].cloud.positions) merged.positions.push_back(T_anchor_k * p);
      merged.intensities.insert(merged.intensities.end(), recent_[k].cloud.intensities.begin(),
                                recent_[k].cloud.intensities.end());
    }
    if (merged.intensities.size() != merged.positions.size()) merged.intensities.clear();
    return merged;
  }

  const CloudMotion* motion_;
  Eigen::Isometry3d M_;
  cal::PairGap gap_;
  std::size_t merge_;
  std::deque<Sweep> recent_;
  std::optional<r::PreparedCloud> target_;
  bool started_ = false;
  hal::Time target_stamp_{};
  Eigen::Isometry3d T_world_target_ = Eigen::Isometry3d::Identity();
};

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

// Single-sweep clouds give a first estimate; the clouds are then merged
// through the latest estimate, and the pairs formed again until it settles.
// The placement of the merged sweeps carries the extrinsic's error into the
// match (a pitch error tilts a merged floor, and the matched motion climbs
// with it), so the estimate converges over passes rather than in one.
// `form(merge, M)` forms the pairs.
template <typename FormPairs>
std::vector<cal::MotionPair> mergedPairs(const FormPairs& form, int merge, int max_passes, const Eigen::Isometry3d& M0,
                                         const cal::HandEyeConfig& solver, int* passes = nullptr) {
  std::vector<cal::MotionPair> pairs = form(1, M0);
  if (passes != nullptr) *passes = 1;
  if (merge <= 1) return pairs;
  Eigen::Isometry3d M = cal::calibrateHandEye(pairs, M0, solver).T_robot_sensor;
  for (int pass = 2; pass <= max_passes; ++pass) {
    pairs = form(merge, M);
    if (passes != nullptr) *passes = pass;
    const Eigen::Isometry3d next = cal::calibrateHandEye(pairs, M0, solver).T_robot_sensor;
    const Eigen::Isometry3d change = M.inverse() * next;
    M = next;
    if (change.translation().norm() < 5e-4 && Eigen::AngleAxisd(change.linear()).angle() < 0.01 * kDegToRad) break;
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

cal::RobustKernel kernelNamed(const std::string& name) {
  if (name == "none") return cal::RobustKernel::none;
  if (name == "cauchy") return cal::RobustKernel::cauchy;
  return cal::RobustKernel::huber;
}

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

// ---- bench calibration ----

struct BenchOptions {
  std::vector<double> durations_s{60, 120, 240};
  std::string world = "room";
  std::uint64_t seed = 1;
  double reference_sigma_m = 0.003;  // a ceiling camera over a grid, per pose
  double reference_sigma_deg = 0.05;
  double voxel_m = 0.1;
  int merge = 8;
  int passes = 4;
  CalibrationMatching matching;
  std::string sensor_motion = "icp";  // icp | truth (the simulator's, isolates the reference noise)
  std::string kernel = "huber";
  bool deskew_true = false;  // deskew and merge through the true extrinsic instead of the estimate
  std::string config;        // its registration section, if given
  cal::PairGap gap;
};

// The configured extrinsic the calibration starts from: the truth moved by
// 3 cm and 1-2 deg, as a mounting measured with a tape would be.
Eigen::Isometry3d offsetGuess(const Eigen::Isometry3d& truth) {
  Eigen::Isometry3d T = truth;
  T.translation() += Eigen::Vector3d(0.03, -0.02, 0.02);
  T.linear() = (Eigen::AngleAxisd(2.0 * kDegToRad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-1.0 * kDegToRad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(1.0 * kDegToRad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix() *
               truth.linear();
  return T;
}

// A scan in the LIDAR frame, deskewed with the simulator's motion seen
// through the extrinsic M (as a recorder would with its odometry).
r::PointCloud deskewedScan(const hal::LidarScan& scan, const hal::sim::Simulator& sim, const Eigen::Isometry3d& M) {
  const PoseLookup lookup = [&sim](hal::Time t) { return std::optional<Eigen::Isometry3d>(sim.T_world_robot(t)); };
  return lidarToRobot(scan, M, lookup).transformed(M.inverse());
}

struct BenchPairs {
  std::vector<cal::MotionPair> pairs;
  std::vector<Eigen::Isometry3d> T_sensor0_sensor1_true;
  std::vector<double> driven_m;  // distance driven at each pair's end
};

// Every sweep gets a noisy reference pose, as from a ceiling camera; the
// pairs are formed on that reference, as the command does.
BenchPairs simulatePairs(hal::sim::Simulator& sim, const CloudMotion* motion, const Eigen::Isometry3d& M_deskew,
                         const Eigen::Isometry3d& M_merge, int merge, const BenchOptions& o) {
  std::mt19937 rng(static_cast<unsigned>(o.seed) + 17);
  const Eigen::Isometry3d truth = sim.T_robot_lidar();
  SweepPairer pairer(motion, M_merge, o.gap, merge);
  BenchPairs out;
  while (auto message = sim.next()) {
    const auto* scan = std::get_if<hal::LidarScan>(&*message);
    if (scan == nullptr) continue;
    const Eigen::Isometry3d T_world_robot_reference =
        cal::withPoseNoise(sim.T_world_robot(scan->stamp), o.reference_sigma_m, o.reference_sigma_deg, rng);
    auto pair = pairer.add(scan->stamp, T_world_robot_reference, [&] { return deskewedScan(*scan, sim, M_deskew); });
    if (!pair) continue;
    const Eigen::Isometry3d T_true =
        truth.inverse() * sim.T_world_robot(pair->t0).inverse() * sim.T_world_robot(pair->t1) * truth;
    if (motion == nullptr) pair->T_sensor0_sensor1 = T_true;
    out.pairs.push_back(*pair);
    out.T_sensor0_sensor1_true.push_back(T_true);
    out.driven_m.push_back(sim.trajectory().routeDistance(scan->stamp));
  }
  return out;
}

// The sensor motions' error against the simulator's, in the robot frame,
// by the way the pair turns: a constant tilt of the measured rotation is
// what biases the mounting's roll and pitch.
void printSensorMotionError(const BenchPairs& bench, const Eigen::Isometry3d& truth) {
  struct Group {
    const char* name;
    std::size_t n = 0;
    Eigen::Vector3d sum_rot = Eigen::Vector3d::Zero(), sum_rot2 = Eigen::Vector3d::Zero();
    Eigen::Vector3d sum_t = Eigen::Vector3d::Zero();
  };
  std::array<Group, 3> groups{Group{"left turns"}, Group{"right turns"}, Group{"straight"}};
  for (std::size_t k = 0; k < bench.pairs.size(); ++k) {
    if (!bench.pairs[k].sensor_valid) continue;
    const Eigen::Isometry3d& T_true = bench.T_sensor0_sensor1_true[k];
    const Eigen::Isometry3d E = T_true.inverse() * bench.pairs[k].T_sensor0_sensor1;
    const Eigen::Vector3d rot_deg = truth.linear() * tslam::geometry::logSO3(E.linear()) / kDegToRad;
    const double yaw_deg =
        tslam::geometry::logSO3(truth.linear() * T_true.linear() * truth.linear().transpose()).z() / kDegToRad;
    Group& g = groups[yaw_deg > 2.0 ? 0 : yaw_deg < -2.0 ? 1 : 2];
    ++g.n;
    g.sum_rot += rot_deg;
    g.sum_rot2 += rot_deg.cwiseProduct(rot_deg);
    g.sum_t += truth.linear() * E.translation() * 1e3;
  }
  std::cout << "# sensor motion error vs the simulator (robot frame): mean [sd] roll pitch yaw deg; mean x y z mm\n";
  for (const Group& g : groups) {
    if (g.n == 0) continue;
    const double n = static_cast<double>(g.n);
    const Eigen::Vector3d mean = g.sum_rot / n;
    const Eigen::Vector3d sd = (g.sum_rot2 / n - mean.cwiseProduct(mean)).cwiseMax(0.0).cwiseSqrt();
    const Eigen::Vector3d t = g.sum_t / n;
    std::cout << std::fixed << std::setprecision(3) << "#   " << std::left << std::setw(12) << g.name << std::right
              << std::setw(5) << g.n << " pairs: " << mean.x() << " [" << sd.x() << "] " << mean.y() << " [" << sd.y()
              << "] " << mean.z() << " [" << sd.z() << "]; " << std::setprecision(2) << t.x() << " " << t.y() << " "
              << t.z() << "\n";
  }
}

void printBenchRow(double duration_s, double driven_m, int passes, const cal::HandEyeResult& result,
                   const Eigen::Isometry3d& truth, const Eigen::Isometry3d& M0) {
  const Eigen::Vector3d dt = result.T_robot_sensor.translation() - truth.translation();
  const Eigen::Vector3d dphi =
      tslam::geometry::logSO3(result.T_robot_sensor.linear() * truth.linear().transpose()) / kDegToRad;
  const bool z_kept = std::abs(result.T_robot_sensor.translation().z() - M0.translation().z()) < 1e-9;
  std::cout << std::fixed << std::setprecision(0) << std::setw(6) << duration_s << std::setw(8) << driven_m
            << std::setw(7) << result.residuals.size() << std::setw(5) << result.rejected.size() << std::setw(7)
            << passes << std::setprecision(2) << std::setw(9) << dt.head<2>().norm() * 1e3 << std::setw(9)
            << dt.z() * 1e3 << (z_kept ? "*" : " ") << std::setprecision(3) << std::setw(8) << dphi.x() << std::setw(8)
            << dphi.y() << std::setw(8) << dphi.z() << std::setw(8) << dphi.norm() << std::setprecision(2)
            << std::setw(8) << std::sqrt(result.covariance(0, 0) + result.covariance(1, 1)) * 1e3
            << std::setprecision(3) << std::setw(8) << std::sqrt(result.covariance(5, 5)) / kDegToRad
            << std::setprecision(2) << std::setw(8) << result.rms_translation_m * 1e3 << "\n";
}

// One drive of `duration_s` on a fresh simulator (same seed: the same
// drive's start), the pairs formed over the passes, then calibrated.
void benchRow(Config config, double duration_s, const Eigen::Isometry3d& M0, const BenchOptions& o,
              const cal::HandEyeConfig& solver) {
  config.sim.duration_s = duration_s + 1.0;
  const Eigen::Isometry3d truth = hal::sim::Simulator(config.sim).T_robot_lidar();
  const CloudMotion icp(config.registration, 0.3);
  const CloudMotion* motion = o.sensor_motion == "truth" ? nullptr : &icp;
  BenchPairs bench;
  auto pass = [&](int merge, const Eigen::Isometry3d& M) {
    hal::sim::Simulator sim(config.sim);
    bench = o.deskew_true ? simulatePairs(sim, motion, truth, truth, merge, o)
                          : simulatePairs(sim, motion, M0, M, merge, o);
    return bench.pairs;
  };
  int passes = 1;
  if (o.sensor_motion == "truth" || o.deskew_true)
    pass(o.merge, M0);
  else
    mergedPairs(pass, o.merge, o.passes, M0, solver, &passes);
  std::vector<cal::MotionPair> pairs;
  for (const cal::MotionPair& p : bench.pairs)
    if (hal::toSeconds(p.t1) <= duration_s) pairs.push_back(p);
  if (motion != nullptr) printSensorMotionError(bench, truth);
  try {
    printBenchRow(duration_s, bench.driven_m.empty() ? 0.0 : bench.driven_m.back(), passes,
                  cal::calibrateHandEye(pairs, M0, solver), truth, M0);
  } catch (const cal::CalibrationError& e) {
    std::cout << std::setw(6) << duration_s << "  " << e.what() << "\n";
  }
}

void runBench(const BenchOptions& o) {
  Config config = loadOrDefault(o.config);
  hal::sim::SimConfig& sc = config.sim;
  sc.world = o.world;
  sc.seed = o.seed;
  sc.camera.enabled = sc.encoders.enabled = sc.imu.enabled = sc.radiation.enabled = false;
  config.registration.sampling.voxel_m = o.voxel_m;
  o.matching.applyTo(config.registration);
  const Eigen::Isometry3d truth = hal::sim::Simulator(sc).T_robot_lidar();
  const Eigen::Isometry3d M0 = offsetGuess(truth);
  cal::HandEyeConfig solver;
  solver.kernel = kernelNamed(o.kernel);
  std::cout << "# bench calibration: world " << o.world << ", seed " << o.seed << ", reference noise "
            << o.reference_sigma_m * 1e3 << " mm / " << o.reference_sigma_deg << " deg per pose, pairs " << o.gap.min_m
            << " m / " << o.gap.min_deg << " deg apart, sensor motion " << o.sensor_motion << ", merge " << o.merge
            << ", voxel " << o.voxel_m << " m, kernel " << o.kernel
            << (o.deskew_true ? ", deskew/merge through the true extrinsic" : "")
            << (o.config.empty() ? "" : ", registration of " + o.config)
            << "\n# true T_robot_lidar: " << describePose(truth) << "\n# configured:        " << describePose(M0)
            << "\n";
  for (double duration : o.durations_s) {
    std::cout << "#   dur  driven  pairs  rej passes  dxy_mm    dz_mm  droll   dpitch  dyaw    drot    sd_xy   sd_yaw "
                 " rms_mm\n";
    benchRow(config, duration, M0, o, solver);
  }
  std::cout << "# dz marked * : not excited by the motion, kept at the configured value (its error is the "
               "configuration's)\n";
}

// ---- bench calibration-tracker ----

struct TrackerBenchOptions {
  int trials = 200;
  double noise_um = 50.0;  // per coordinate
};

// The tracker method on synthetic surveys (SyntheticTrackerSurvey: the
// robot plate and bore, the VLP-16 base, rim and marks) with tracker noise:
// the extrinsic's error against the known one over many noise draws.
void runTrackerBench(const TrackerBenchOptions& o) {
  cal::SyntheticTrackerSurvey survey;
  survey.T_tracker_robot.translation() = Eigen::Vector3d(2.5, -1.0, -0.4);
  survey.T_tracker_robot.linear() = Eigen::AngleAxisd(30.0 * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  survey.T_robot_sensor.translation() = Eigen::Vector3d(0.25, -0.02, 0.75);
  survey.T_robot_sensor.linear() = (Eigen::AngleAxisd(-90.0 * kDegToRad, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.8 * kDegToRad, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(1.5 * kDegToRad, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  survey.noise_m = o.noise_um * 1e-6;
  double sum_t2 = 0, max_t = 0, sum_r2 = 0, max_r = 0, sum_fit = 0;
  std::size_t fits = 0;
  for (int trial = 0; trial < o.trials; ++trial) {
    survey.seed = static_cast<unsigned>(trial) + 1;
    const cal::TrackerModelResult r = cal::calibrateFromTrackerModel(survey.measure(), survey.config());
    const double dt = (r.T_robot_sensor.translation() - survey.T_robot_sensor.translation()).norm() * 1e6;
    const double dr =
        Eigen::AngleAxisd(r.T_robot_sensor.linear().transpose() * survey.T_robot_sensor.linear()).angle() / kDegToRad;
    sum_t2 += dt * dt;
    sum_r2 += dr * dr;
    max_t = std::max(max_t, dt);
    max_r = std::max(max_r, dr);
    for (const auto& f : r.features) {
      sum_fit += f.rms_m * 1e6;
      ++fits;
    }
  }
  const auto n = static_cast<double>(o.trials);
  std::cout << std::fixed << std::setprecision(1) << "# bench calibration-tracker: " << o.trials
            << " synthetic surveys, tracker noise " << o.noise_um << " um per coordinate\n"
            << "translation error: rms " << std::sqrt(sum_t2 / n) << " um, max " << max_t << " um\n"
            << std::setprecision(4) << "rotation error:    rms " << std::sqrt(sum_r2 / n) << " deg, max " << max_r
            << " deg\n"
            << std::setprecision(1) << "feature fit rms:   mean " << sum_fit / static_cast<double>(fits) << " um\n";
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

void addBenchCalibrationCommand(CLI::App& bench) {
  auto o = std::make_shared<BenchOptions>();
  auto* cmd = bench.add_subcommand("calibration", "hand-eye calibration on the simulator vs its true T_robot_lidar");
  cmd->add_option("--durations", o->durations_s, "seconds of driving used, one row each")->delimiter(',');
  cmd->add_option("--world", o->world, "simulated world")->check(CLI::IsMember({"room", "ring", "city"}));
  cmd->add_option("--seed", o->seed, "simulator seed");
  cmd->add_option("--reference-sigma-m", o->reference_sigma_m, "reference pose noise, metres per axis");
  cmd->add_option("--reference-sigma-deg", o->reference_sigma_deg, "reference pose noise, degrees per axis");
  cmd->add_option("--voxel", o->voxel_m, "cloud voxel size, metres")->check(kPositive);
  cmd->add_option("--merge", o->merge, "sweeps merged into each matched cloud")->check(CLI::Range(1, 100));
  cmd->add_option("--passes", o->passes, "at most this many passes (the first with single sweeps)")
      ->check(CLI::Range(1, 10));
  addMatchingOptions(*cmd, o->matching);
  cmd->add_option("--sensor-motion", o->sensor_motion, "icp | truth (the simulator's: isolates the reference noise)")
      ->check(CLI::IsMember({"icp", "truth"}));
  cmd->add_option("--kernel", o->kernel, "robust kernel: huber | cauchy | none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  cmd->add_flag("--deskew-true", o->deskew_true, "deskew and merge through the true extrinsic (diagnostic)");
  cmd->add_option("--config", o->config, "configuration whose registration section the matches use");
  cmd->add_option("--min-pair-m", o->gap.min_m, "a pair spans at least this much reference motion...")
      ->check(kPositive);
  cmd->add_option("--min-pair-deg", o->gap.min_deg, "...or this much rotation")->check(kPositive);
  cmd->callback([o] { runBench(*o); });

  auto t = std::make_shared<TrackerBenchOptions>();
  auto* tracker = bench.add_subcommand("calibration-tracker", "tracker-model calibration on synthetic noisy surveys");
  tracker->add_option("--trials", t->trials, "noise draws")->check(kPositive);
  tracker->add_option("--noise-um", t->noise_um, "tracker noise per coordinate, micrometres")->check(kNonNegative);
  tracker->callback([t] { runTrackerBench(*t); });
}

}  // namespace tslam::app::cli
