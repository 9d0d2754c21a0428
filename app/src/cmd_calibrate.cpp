// tunnelslam calibrate handeye | tracker: the sensor-to-robot extrinsic,
// printed as the pipeline's YAML block with the report as comments above it;
// tunnelslam bench calibration: the hand-eye method on the simulator against
// its true extrinsic, as a function of the amount of motion.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/estimation/calibration/hand_eye.hpp"
#include "tslam/estimation/calibration/tracker_model.hpp"
#include "tslam/estimation/lie.hpp"
#include "tslam/hal/sim/simulator.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app::cli {

namespace {

namespace cal = tslam::estimation::calibration;
namespace r = tslam::registration;
namespace fs = std::filesystem;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// ---- the YAML block and the report ----

// Z-Y-X (yaw, pitch, roll), degrees, as ExtrinsicConfig.
Eigen::Vector3d rpyDeg(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))) / kDegToRad;
}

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

struct PairGap {
  double min_m = 0.3;    // a pair spans at least this much motion of the reference...
  double min_deg = 5.0;  // ...or this much rotation
};

bool movedEnough(const Eigen::Isometry3d& T_robot0_robot1, const PairGap& gap) {
  return T_robot0_robot1.translation().norm() >= gap.min_m ||
         Eigen::AngleAxisd(T_robot0_robot1.linear()).angle() >= gap.min_deg * kDegToRad;
}

// Each frame is paired with the next one that moved enough (by the reference).
std::vector<std::pair<std::size_t, std::size_t>> pairFrames(const std::vector<Frame>& frames, const PairGap& gap) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::size_t anchor = 0;
  for (std::size_t j = 1; j < frames.size(); ++j) {
    if (!movedEnough(frames[anchor].T_world_robot.inverse() * frames[j].T_world_robot, gap)) continue;
    pairs.emplace_back(anchor, j);
    anchor = j;
  }
  return pairs;
}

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

cal::MotionPair referenceMotion(const Frame& a, const Frame& b) {
  cal::MotionPair p;
  p.t0 = a.stamp;
  p.t1 = b.stamp;
  p.T_robot0_robot1 = a.T_world_robot.inverse() * b.T_world_robot;
  return p;
}

// The SMS between two clouds: T_sensor0_sensor1 = T_target_source with the
// later cloud as source, started from the reference motion seen through the
// configured extrinsic.
class CloudMotion {
 public:
  CloudMotion(const r::RegistrationConfig& config, double min_fitness)
      : config_(config), method_(r::makeRegistration(config)), min_fitness_(min_fitness) {}

  void measure(const r::PreparedCloud& target, const r::PreparedCloud& source, const Eigen::Isometry3d& M0,
               cal::MotionPair& pair) const {
    const Eigen::Isometry3d guess = M0.inverse() * pair.T_robot0_robot1 * M0;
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
  r::PreparedCloud prepare(const r::PointCloud& cloud) const {
    return r::PreparedCloud::build(cloud, config_.sampling, config_.normals);
  }

 private:
  r::RegistrationConfig config_;
  std::unique_ptr<r::Registration> method_;
  double min_fitness_;
};

r::PointCloud readCloudFile(const fs::path& path) {
  try {
    return r::readCloud(path).cloud;
  } catch (const r::CloudFileError& e) {
    throw CommandFailure(e.what());
  }
}

std::vector<cal::MotionPair> cloudPairs(const std::vector<Frame>& frames, const PairGap& gap, const CloudMotion& motion,
                                        const Eigen::Isometry3d& M0) {
  std::vector<cal::MotionPair> pairs;
  std::optional<r::PreparedCloud> target;
  std::size_t target_index = frames.size();
  for (const auto& [i, j] : pairFrames(frames, gap)) {
    if (target_index != i) target = motion.prepare(readCloudFile(frames[i].cloud));
    r::PreparedCloud source = motion.prepare(readCloudFile(frames[j].cloud));
    cal::MotionPair p = referenceMotion(frames[i], frames[j]);
    motion.measure(*target, source, M0, p);
    pairs.push_back(p);
    target = std::move(source);
    target_index = j;
  }
  return pairs;
}

std::vector<cal::MotionPair> posePairs(const std::vector<Frame>& frames, const PairGap& gap) {
  std::vector<cal::MotionPair> pairs;
  for (const auto& [i, j] : pairFrames(frames, gap)) {
    cal::MotionPair p = referenceMotion(frames[i], frames[j]);
    p.T_sensor0_sensor1 = frames[i].T_world_sensor->inverse() * *frames[j].T_world_sensor;
    pairs.push_back(p);
  }
  return pairs;
}

struct HandEyeOptions {
  std::string reference, clouds, sensor_poses, sensor = "lidar", config, out, kernel = "huber";
  PairGap gap;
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
  std::vector<cal::MotionPair> pairs;
  if (!o.clouds.empty()) {
    const auto frames = withReference(reference, listClouds(o.clouds), "clouds", [](const auto& s, const auto& T) {
      return Frame{s.first, T, s.second, std::nullopt};
    });
    if (o.voxel_m >= 0.0) config.registration.sampling.voxel_m = o.voxel_m;
    pairs = cloudPairs(frames, o.gap, CloudMotion(config.registration, o.min_fitness), M0);
  } else {
    const eval::Trajectory sensor = readTrajectory(o.sensor_poses);
    std::vector<std::pair<hal::Time, Eigen::Isometry3d>> samples;
    for (const auto& p : sensor) samples.emplace_back(p.stamp, p.T_world_robot);
    const auto frames = withReference(reference, samples, "sensor poses", [](const auto& s, const auto& T) {
      return Frame{s.first, T, {}, s.second};
    });
    pairs = posePairs(frames, o.gap);
  }
  cal::HandEyeConfig solver = o.solver;
  solver.kernel = kernelNamed(o.kernel);
  try {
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
  std::vector<double> durations_s{30, 60, 120, 180, 300};
  std::string world = "room";
  std::uint64_t seed = 1;
  double reference_sigma_m = 0.003;  // a ceiling camera over a grid, per pose
  double reference_sigma_deg = 0.05;
  double voxel_m = 0.1;
};

Eigen::Isometry3d noisyPose(const Eigen::Isometry3d& T, const BenchOptions& o, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  estimation::Vector6d xi;
  for (int k = 0; k < 3; ++k) xi[k] = o.reference_sigma_m * g(rng);
  for (int k = 3; k < 6; ++k) xi[k] = o.reference_sigma_deg * kDegToRad * g(rng);
  return T * estimation::expSE3(xi);
}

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
// through the configured extrinsic (as a recorder would with its odometry).
r::PointCloud deskewedScan(const hal::LidarScan& scan, const hal::sim::Simulator& sim, const Eigen::Isometry3d& M0) {
  const PoseLookup lookup = [&sim](hal::Time t) { return std::optional<Eigen::Isometry3d>(sim.T_world_robot(t)); };
  return lidarToRobot(scan, M0, lookup).transformed(M0.inverse());
}

struct BenchPairs {
  std::vector<cal::MotionPair> pairs;
  std::vector<double> driven_m;  // distance driven at each pair's end
};

BenchPairs simulatePairs(hal::sim::Simulator& sim, const CloudMotion& motion, const Eigen::Isometry3d& M0,
                         const BenchOptions& o) {
  std::mt19937 rng(static_cast<unsigned>(o.seed) + 17);
  BenchPairs out;
  std::optional<r::PreparedCloud> previous;
  Frame last;                                                      // with the noisy reference pose
  Eigen::Isometry3d T_world_last = Eigen::Isometry3d::Identity();  // true: pairs are chosen on the true motion
  while (auto message = sim.next()) {
    const auto* scan = std::get_if<hal::LidarScan>(&*message);
    if (scan == nullptr) continue;
    const Eigen::Isometry3d T_world_robot = sim.T_world_robot(scan->stamp);
    if (previous && !movedEnough(T_world_last.inverse() * T_world_robot, PairGap{})) continue;
    const Frame frame{scan->stamp, noisyPose(T_world_robot, o, rng), {}, std::nullopt};
    r::PreparedCloud cloud = motion.prepare(deskewedScan(*scan, sim, M0));
    if (previous) {
      cal::MotionPair p = referenceMotion(last, frame);
      motion.measure(*previous, cloud, M0, p);
      out.pairs.push_back(p);
      out.driven_m.push_back(sim.trajectory().routeDistance(scan->stamp));
    }
    previous = std::move(cloud);
    last = frame;
    T_world_last = T_world_robot;
  }
  return out;
}

void printBenchRow(double duration_s, double driven_m, const cal::HandEyeResult& result, const Eigen::Isometry3d& truth,
                   const Eigen::Isometry3d& M0) {
  const Eigen::Vector3d dt = result.T_robot_sensor.translation() - truth.translation();
  const Eigen::Vector3d dphi =
      estimation::logSO3(result.T_robot_sensor.linear() * truth.linear().transpose()) / kDegToRad;
  const bool z_kept = std::abs(result.T_robot_sensor.translation().z() - M0.translation().z()) < 1e-9;
  std::cout << std::fixed << std::setprecision(0) << std::setw(6) << duration_s << std::setw(8) << driven_m
            << std::setw(7) << result.residuals.size() << std::setw(5) << result.rejected.size() << std::setprecision(2)
            << std::setw(9) << dt.head<2>().norm() * 1e3 << std::setw(9) << dt.z() * 1e3 << (z_kept ? "*" : " ")
            << std::setprecision(3) << std::setw(8) << dphi.x() << std::setw(8) << dphi.y() << std::setw(8) << dphi.z()
            << std::setw(8) << dphi.norm() << std::setprecision(2) << std::setw(8)
            << std::sqrt(result.covariance(0, 0) + result.covariance(1, 1)) * 1e3 << std::setprecision(3)
            << std::setw(8) << std::sqrt(result.covariance(5, 5)) / kDegToRad << std::setprecision(2) << std::setw(8)
            << result.rms_translation_m * 1e3 << "\n";
}

void runBench(const BenchOptions& o) {
  Config config;
  hal::sim::SimConfig& sc = config.sim;
  sc.world = o.world;
  sc.seed = o.seed;
  sc.duration_s = *std::max_element(o.durations_s.begin(), o.durations_s.end()) + 1.0;
  sc.camera.enabled = sc.encoders.enabled = sc.imu.enabled = sc.radiation.enabled = false;
  hal::sim::Simulator sim(sc);
  const Eigen::Isometry3d truth = sim.T_robot_lidar();
  const Eigen::Isometry3d M0 = offsetGuess(truth);
  config.registration.sampling.voxel_m = o.voxel_m;
  const BenchPairs bench = simulatePairs(sim, CloudMotion(config.registration, 0.3), M0, o);
  cal::HandEyeConfig solver;
  std::cout << "# bench calibration: world " << o.world << ", seed " << o.seed << ", reference noise "
            << o.reference_sigma_m * 1e3 << " mm / " << o.reference_sigma_deg << " deg per pose, voxel " << o.voxel_m
            << " m\n# true T_robot_lidar: " << describePose(truth) << "\n# configured:        " << describePose(M0)
            << "\n#   dur  driven  pairs  rej   dxy_mm    dz_mm  droll   dpitch  dyaw    drot    sd_xy   sd_yaw "
               " rms_mm\n";
  for (double duration : o.durations_s) {
    std::vector<cal::MotionPair> pairs;
    double driven = 0.0;
    for (std::size_t k = 0; k < bench.pairs.size(); ++k)
      if (hal::toSeconds(bench.pairs[k].t1) <= duration) {
        pairs.push_back(bench.pairs[k]);
        driven = bench.driven_m[k];
      }
    try {
      printBenchRow(duration, driven, cal::calibrateHandEye(pairs, M0, solver), truth, M0);
    } catch (const cal::CalibrationError& e) {
      std::cout << std::setw(6) << duration << "  " << e.what() << "\n";
    }
  }
  std::cout << "# dz marked * : not excited by the motion, kept at the configured value (its error is the "
               "configuration's)\n";
}

}  // namespace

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
  h->add_option("--min-pair-m", he->gap.min_m, "a pair spans at least this much reference motion...")
      ->check(CLI::PositiveNumber);
  h->add_option("--min-pair-deg", he->gap.min_deg, "...or this much rotation")->check(CLI::PositiveNumber);
  h->add_option("--voxel", he->voxel_m, "cloud voxel size, metres (overrides registration.sampling.voxel_m)")
      ->check(CLI::NonNegativeNumber);
  h->add_option("--min-fitness", he->min_fitness, "matches below this fitness are rejected")
      ->check(CLI::Range(0.0, 1.0));
  h->add_option("--pair-sigma-m", he->solver.pair_sigma_m, "expected translation error of one pair")
      ->check(CLI::PositiveNumber);
  h->add_option("--pair-sigma-deg", he->solver.pair_sigma_deg, "expected rotation error of one pair")
      ->check(CLI::PositiveNumber);
  h->add_option("--kernel", he->kernel, "robust kernel: huber | cauchy | none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  h->add_option("--min-pairs", he->solver.min_pairs, "usable pairs needed")->check(CLI::PositiveNumber);
  h->add_option("--out", he->out, "also write the output to this file");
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
      ->check(CLI::PositiveNumber);
  t->add_option("--out", tr->out, "also write the output to this file");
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
  cmd->add_option("--voxel", o->voxel_m, "cloud voxel size, metres")->check(CLI::PositiveNumber);
  cmd->callback([o] { runBench(*o); });
}

}  // namespace tslam::app::cli
