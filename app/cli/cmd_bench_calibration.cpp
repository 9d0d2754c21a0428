// tunnelslam bench calibration: the hand-eye method on the simulator against
// its true extrinsic, as a function of the amount of motion; and
// bench calibration-tracker: the tracker model on synthetic noisy surveys.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

#include "calibrate_cli.hpp"
#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/app/sensor_motion.hpp"
#include "tslam/estimation/calibration/synthetic_tracker.hpp"
#include "tslam/estimation/calibration/tracker_model.hpp"
#include "tslam/geometry/lie.hpp"
#include "tslam/geometry/rotation.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app::cli {

namespace {

namespace cal = tslam::estimation::calibration;
namespace r = tslam::registration;

using geometry::kDegToRad;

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
    const Eigen::Vector3d rot_deg = truth.linear() * geometry::logSO3(E.linear()) / kDegToRad;
    const double yaw_deg =
        geometry::logSO3(truth.linear() * T_true.linear() * truth.linear().transpose()).z() / kDegToRad;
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
      geometry::logSO3(result.T_robot_sensor.linear() * truth.linear().transpose()) / kDegToRad;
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
