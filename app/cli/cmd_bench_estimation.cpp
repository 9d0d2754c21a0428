// tunnelslam bench estimation: open-chain drift of the EKF on the simulated
// ring for each sensor combination (wheel; wheel+IMU; wheel+IMU+VO), its
// consistency (NEES against chi-square bounds), and its speed.
//
// Two passes over the same seeded simulation: one without the camera for
// wheel and wheel+IMU (rendering RGB-D frames is most of the cost), one
// with it for wheel+IMU+VO (optionally shorter and at a lower camera rate).
// The simulator's sensor streams are seeded per sensor, so the encoder and
// IMU data of both passes are identical.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "bench_estimation.hpp"
#include "vo_record.hpp"
#include "tslam/geometry/rotation.hpp"
#include "tslam/app/config.hpp"
#include "tslam/estimation/odometry.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app::cli {

namespace {

namespace est = tslam::estimation;
using namespace bench_estimation;  // Drift, Combination, Checkpoints, the report
using Clock = std::chrono::steady_clock;

using geometry::kRadToDeg;
constexpr double kDof = 6.0;  // pose NEES dimension
// Per-sample 95 % two-sided chi-square(6) interval.
constexpr double kChi2Low = 1.237, kChi2High = 14.449;

double headingDeg(const Eigen::Matrix3d& R) { return geometry::radToDeg(geometry::yawOf(R)); }

double wrapDeg(double a) { return std::remainder(a, 360.0); }

std::vector<double> xyzRpy(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d ypr = T.linear().eulerAngles(2, 1, 0);
  return {T.translation().x(), T.translation().y(), T.translation().z(), ypr[2], ypr[1], ypr[0]};
}

// The estimation config matched to the simulated robot: geometry,
// mountings and the IMU's data sheet (noise densities at its rate).
est::EstimationConfig matchedConfig(const est::EstimationConfig& base, const hal::sim::Simulator& sim) {
  est::EstimationConfig c = base;
  const auto& s = sim.config();
  c.kinematics.platform = s.platform.kind == "mecanum" ? est::Platform::mecanum : est::Platform::differential;
  c.kinematics.wheel_radius_m = s.platform.wheel_radius_m;
  c.kinematics.track_width_m = s.platform.track_width_m;
  c.kinematics.wheelbase_m = s.platform.wheelbase_m;
  c.kinematics.ticks_per_revolution = s.encoders.ticks_per_revolution;
  const double rate = std::sqrt(s.imu.rate_hz);
  c.ekf.gyro_noise_rad_s = s.imu.gyro_noise_density * rate;
  c.ekf.accel_noise_m_s2 = s.imu.accel_noise_density * rate;
  c.ekf.gyro_bias_sigma_rad_s = std::max(s.imu.gyro_initial_bias_sigma, 1e-6);
  c.ekf.accel_bias_sigma_m_s2 = std::max(s.imu.accel_initial_bias_sigma, 1e-6);
  c.ekf.gyro_bias_walk_rad_s2 = s.imu.gyro_bias_random_walk;
  c.ekf.accel_bias_walk_m_s3 = s.imu.accel_bias_random_walk;
  const auto imu = xyzRpy(sim.T_robot_imu());
  c.ekf.imu_rpy_robot_rad = {imu[3], imu[4], imu[5]};
  c.ekf.camera_xyz_rpy_robot = xyzRpy(sim.T_robot_camera());
  const double e = s.encoders.scale_error_sigma;
  c.ekf.wheel_scale_sigma = std::max(e / 2.0, 1e-6);
  c.ekf.wheel_lateral_sigma = std::max(e / 2.0, 1e-6);
  c.ekf.wheel_yaw_sigma_rad_m = std::max(e / (s.platform.wheelbase_m + s.platform.track_width_m), 1e-6);
  return c;
}

Combination makeCombination(std::string name, const est::EstimationConfig& c, bool imu, bool vo,
                            const Eigen::Isometry3d& T_start, std::size_t checkpoints) {
  est::EstimationConfig x = c;
  x.ekf.gyro.enabled = x.ekf.gravity.enabled = imu;
  x.ekf.vo.enabled = vo;
  Combination k{std::move(name), est::Odometry(x, T_start), {}};
  k.drift.resize(checkpoints);
  return k;
}

// The error as the filter's covariance defines it: T_est = T_true Exp(e), e = (rho, phi).
geometry::Vector6d poseError(const est::PoseEstimate& pose, const Eigen::Isometry3d& T_world_robot) {
  return geometry::logSE3(T_world_robot.inverse() * pose.T_odom_robot);
}

void evaluate(Combination& k, const Eigen::Isometry3d& T_world_robot, bool nees) {
  const auto pose = k.odometry.ekf().latest();
  if (!pose) return;
  const double position = (pose->T_odom_robot.translation() - T_world_robot.translation()).norm();
  const double heading =
      std::abs(wrapDeg(headingDeg(pose->T_odom_robot.linear()) - headingDeg(T_world_robot.linear())));
  k.max_position_m = std::max(k.max_position_m, position);
  k.max_heading_deg = std::max(k.max_heading_deg, heading);
  if (!nees) return;
  const geometry::Vector6d e = poseError(*pose, T_world_robot);
  const double value = e.dot(pose->covariance.ldlt().solve(e));
  const Eigen::Vector3d rho = e.head<3>(), phi = e.tail<3>();
  const double position_value = rho.dot(pose->covariance.topLeftCorner<3, 3>().ldlt().solve(rho));
  const double rotation_value = phi.dot(pose->covariance.bottomRightCorner<3, 3>().ldlt().solve(phi));
  if (!std::isfinite(value) || !std::isfinite(position_value) || !std::isfinite(rotation_value)) return;
  k.nees_sum += value;
  k.nees_position_sum += position_value;
  k.nees_rotation_sum += rotation_value;
  ++k.nees_samples;
  if (value >= kChi2Low && value <= kChi2High) ++k.nees_inside;
  if (value > kChi2High) ++k.nees_above;
}

// Mean gyro bias over a sliding window: the IMU's angular rate (robot
// frame) minus the truth's, differenced from consecutive true poses.
class TrueGyroBias {
 public:
  explicit TrueGyroBias(const Eigen::Matrix3d& R_robot_imu) : R_robot_imu_(R_robot_imu) {}
  void add(const hal::ImuSample& imu, const Eigen::Isometry3d& T_world_robot) {
    if (previous_) {
      const double dt = hal::toSeconds(imu.stamp - previous_->first);
      const Eigen::Vector3d w_true = geometry::logSO3(previous_->second.linear().transpose() * T_world_robot.linear()) / dt;
      window_.push_back(R_robot_imu_ * imu.angular_velocity_rad_s - w_true);
      sum_ += window_.back();
      if (window_.size() > kWindow) {
        sum_ -= window_.front();
        window_.pop_front();
      }
    }
    previous_ = {imu.stamp, T_world_robot};
  }
  Eigen::Vector3d mean() const {
    return window_.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(sum_ / static_cast<double>(window_.size()));
  }

 private:
  static constexpr std::size_t kWindow = 2000;  // 10 s at 200 Hz
  Eigen::Matrix3d R_robot_imu_;
  std::optional<std::pair<hal::Time, Eigen::Isometry3d>> previous_;
  std::deque<Eigen::Vector3d> window_;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
};

// One CSV row per combination at 10 Hz: errors in the true robot frame
// and the filter's own sigmas, the gyro bias, wheel calibration and VO bias.
void traceRow(std::ostream& out, const Combination& k, double t_s, double driven_m, double speed_m_s,
              const Eigen::Isometry3d& T_world_robot, const Eigen::Vector3d& true_gyro_bias) {
  const auto pose = k.odometry.ekf().latest();
  if (!pose) return;
  const Eigen::Vector3d d_robot =
      T_world_robot.linear().transpose() * (pose->T_odom_robot.translation() - T_world_robot.translation());
  const double yaw_err = wrapDeg(headingDeg(pose->T_odom_robot.linear()) - headingDeg(T_world_robot.linear()));
  const geometry::Vector6d e = poseError(*pose, T_world_robot);
  const double nees = e.dot(pose->covariance.ldlt().solve(e));
  const Eigen::Vector3d bg = k.odometry.ekf().gyroBias(), c = k.odometry.ekf().wheelCalibration();
  const geometry::Vector6d vb = k.odometry.ekf().voBias();
  const Eigen::MatrixXd P = k.odometry.ekf().stateCovariance();
  out << k.name << ',' << t_s << ',' << driven_m << ',' << speed_m_s << ',' << d_robot.x() << ',' << d_robot.y() << ','
      << std::sqrt(pose->covariance(1, 1)) << ',' << yaw_err << ',' << std::sqrt(pose->covariance(5, 5)) * kRadToDeg
      << ',' << nees << ',' << bg.z() << ',' << std::sqrt(P(14, 14)) << ',' << true_gyro_bias.z() << ',' << c.z() << ','
      << std::sqrt(P(20, 20)) << ',' << vb(4) << ',' << vb(5) << ',' << std::sqrt(P(26, 26)) << ',' << c.x() << ','
      << std::sqrt(P(18, 18)) << '\n';
}
constexpr const char* kTraceHeader =
    "combination,t_s,driven_m,speed_m_s,along_err_m,lateral_err_m,lateral_sigma_m,yaw_err_deg,yaw_sigma_deg,nees,"
    "gyro_bias_z,gyro_bias_z_sigma,true_gyro_bias_z,wheel_yaw_per_m,wheel_yaw_per_m_sigma,vo_pitch_bias_per_m,"
    "vo_yaw_bias_per_m,vo_yaw_bias_per_m_sigma,wheel_scale,wheel_scale_sigma\n";

void recordCheckpoint(Combination& k, std::size_t i, const Eigen::Isometry3d& T_world_robot) {
  const auto pose = k.odometry.ekf().latest();
  Drift& d = k.drift[i];
  d.reached = true;
  d.final_position_m = (pose->T_odom_robot.translation() - T_world_robot.translation()).norm();
  d.final_heading_deg = std::abs(wrapDeg(headingDeg(pose->T_odom_robot.linear()) - headingDeg(T_world_robot.linear())));
  d.max_position_m = std::max(k.max_position_m, d.final_position_m);
  d.max_heading_deg = std::max(k.max_heading_deg, d.final_heading_deg);
}

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// A long run reports each checkpoint as it is reached (stderr), so a run cut
// short still leaves its figures.
void reportProgress(const std::vector<Combination>& combos, std::size_t i, const std::string& label, double wall_s) {
  std::cerr << std::fixed << std::setprecision(3) << "bench estimation: " << label << " reached after " << wall_s
            << " s wall\n";
  for (const auto& k : combos) {
    const Drift& d = k.drift[i];
    std::cerr << "  " << std::left << std::setw(14) << k.name << std::right << " final pos " << d.final_position_m
              << " m, max pos " << d.max_position_m << " m, final hdg " << d.final_heading_deg << " deg, max hdg "
              << d.max_heading_deg << " deg, NEES mean so far "
              << k.nees_sum / static_cast<double>(std::max<std::size_t>(k.nees_samples, 1)) << "\n";
  }
}

// What the VO pass does with the camera: live (render and run VO), or
// replay a record; either way it measures VO's error.
struct VoSource {
  std::ostream* record = nullptr;
  std::deque<est::VoIncrement> replay;  // remaining, in stamp order
  bool replaying = false;
  VoErrorStats stats;
  Eigen::Isometry3d T_robot_camera = Eigen::Isometry3d::Identity();

  void measure(const est::VoIncrement& vo, const hal::sim::Simulator& sim) {
    const Eigen::Isometry3d T_true = sim.T_world_robot(vo.stamp_from).inverse() * sim.T_world_robot(vo.stamp);
    const Eigen::Isometry3d T_vo = T_robot_camera * vo.T_from_to_camera * T_robot_camera.inverse();
    const geometry::Matrix6d Ad = geometry::adjointSE3(T_robot_camera);
    const geometry::Vector6d error = geometry::logSE3(T_true.inverse() * T_vo);
    if (record) writeVoIncrement(*record, vo, error, T_true.translation().norm());
    stats.add(error, Ad * vo.covariance * Ad.transpose(), T_true.translation().norm());
  }
};

struct BenchOptions {
  bool json = false;
  double distance_m = 0;     // 0: the full ring
  double vo_distance_m = 0;  // wheel+IMU+VO pass length; 0: as distance_m
  double camera_rate_hz = 10.0;
  bool pipeline_defaults = false;  // the estimation defaults the pipeline runs, not matched to the simulator
  std::string trace_csv;
  std::string config_file;  // estimation and simulator settings (default: the built-in defaults)
  std::string vo_record;    // write the VO increments of the camera pass (CSV)
  std::string vo_replay;    // feed recorded VO increments instead of rendering the camera
  std::uint64_t seed = 1;
};

hal::sim::SimConfig benchSim(const Config& base, const BenchOptions& opt, double target_m, bool camera) {
  hal::sim::SimConfig sc = base.sim;
  sc.world = "ring";
  sc.seed = opt.seed;
  sc.lidar.enabled = false;
  sc.radiation.enabled = false;
  sc.camera.enabled = camera;
  sc.camera.rate_hz = opt.camera_rate_hz;
  // Cruise time plus stops and margin; the pass stops once target_m is driven.
  sc.duration_s = target_m / sc.trajectory.speed_m_s * 1.25 + 120.0;
  return sc;
}

// Recorded increments stamped before `t` go to every combination: a live
// camera frame comes after the encoder and IMU messages of its own stamp
// (the simulator breaks ties by stream), and so does its increment here.
void replayVo(VoSource& vo, hal::Time t, std::vector<Combination>& combos, const hal::sim::Simulator& sim) {
  while (!vo.replay.empty() && vo.replay.front().stamp < t) {
    for (auto& k : combos) {
      const auto t0 = Clock::now();
      k.odometry.ekf().addVo(vo.replay.front());
      k.vo_busy_s += seconds(Clock::now() - t0);
      ++k.vo_frames;
      ++k.vo_estimates;
    }
    vo.measure(vo.replay.front(), sim);
    vo.replay.pop_front();
  }
}

// Feeds one simulation to the combinations until target_m is driven; `vo`
// (the VO pass) measures VO's error and may replay recorded increments.
void runPass(hal::sim::Simulator& sim, std::vector<Combination>& combos, const Checkpoints& checkpoints,
             double target_m, std::ostream* trace, VoSource* vo) {
  const double start_m = sim.trajectory().routeDistance(hal::Time{});
  TrueGyroBias true_bias(sim.T_robot_imu().linear());
  std::size_t next_checkpoint = 0, imu_samples = 0;
  double next_eval_s = 1.0, next_trace_s = 0.1, driven_m = 0, last_stamp_s = 0;
  const auto wall_start = Clock::now();
  while (auto message = sim.next()) {
    const bool is_imu = std::holds_alternative<hal::ImuSample>(*message);
    const bool is_camera = std::holds_alternative<hal::RgbdFrame>(*message);
    if (!is_imu && !is_camera && !std::holds_alternative<hal::EncoderTicks>(*message)) continue;
    if (vo && vo->replaying) replayVo(*vo, hal::stampOf(*message), combos, sim);
    for (auto& k : combos) {
      const auto t0 = Clock::now();
      k.odometry.process(*message);
      const double busy = seconds(Clock::now() - t0);
      if (is_camera) {
        k.vo_busy_s += busy;
        if (k.odometry.config().ekf.vo.enabled) {
          ++k.vo_frames;
          if (k.odometry.lastVo().increment) {
            ++k.vo_estimates;
            if (vo && &k == &combos.front()) vo->measure(*k.odometry.lastVo().increment, sim);
          }
        }
      } else {
        k.odometry_busy_s += busy;
      }
    }
    if (!is_imu) continue;
    ++imu_samples;
    const hal::Time t = hal::stampOf(*message);
    last_stamp_s = hal::toSeconds(t);
    driven_m = sim.trajectory().routeDistance(t) - start_m;
    const Eigen::Isometry3d T_world_robot = sim.T_world_robot(t);
    true_bias.add(std::get<hal::ImuSample>(*message), T_world_robot);
    if (last_stamp_s >= next_eval_s) {
      for (auto& k : combos) evaluate(k, T_world_robot, last_stamp_s > 10.0);
      next_eval_s += 1.0;
    }
    if (trace && last_stamp_s >= next_trace_s) {
      for (auto& k : combos)
        traceRow(*trace, k, last_stamp_s, driven_m, sim.trajectory().speed(t), T_world_robot, true_bias.mean());
      next_trace_s += 0.1;
    }
    while (next_checkpoint < checkpoints.size() && driven_m >= checkpoints[next_checkpoint].second) {
      for (auto& k : combos) recordCheckpoint(k, next_checkpoint, T_world_robot);
      reportProgress(combos, next_checkpoint, checkpoints[next_checkpoint].first, seconds(Clock::now() - wall_start));
      ++next_checkpoint;
    }
    if (driven_m >= target_m) break;
  }
  for (auto& k : combos) {
    k.imu_samples = imu_samples;
    k.driven_m = driven_m;
    k.simulated_s = last_stamp_s;
    k.wall_s = seconds(Clock::now() - wall_start);
  }
}

void runBench(const BenchOptions& opt) {
  const Config base = opt.config_file.empty() ? Config{} : loadConfig(opt.config_file);
  const double ring_m = base.sim.ring.circumference_m;
  const double target_m = opt.distance_m > 0 ? opt.distance_m : ring_m;
  const double vo_target_m = opt.vo_distance_m > 0 ? std::min(opt.vo_distance_m, target_m) : target_m;
  const Checkpoints checkpoints{{"200 m", 200.0}, {"1 km", 1000.0}, {"full ring", ring_m}};
  std::unique_ptr<std::ofstream> trace;
  if (!opt.trace_csv.empty()) {
    trace = std::make_unique<std::ofstream>(opt.trace_csv);
    if (!*trace) throw CommandFailure("bench estimation: cannot write the trace " + opt.trace_csv);
    *trace << std::setprecision(9) << kTraceHeader;
  }

  // A bad record fails here, not after the first pass.
  VoSource vo;
  std::unique_ptr<std::ofstream> record;
  if (!opt.vo_record.empty()) {
    record = std::make_unique<std::ofstream>(opt.vo_record);
    if (!*record) throw CommandFailure("bench estimation: cannot write the VO record " + opt.vo_record);
    *record << std::setprecision(17) << kVoRecordHeader;
    vo.record = record.get();
  }
  if (!opt.vo_replay.empty()) {
    vo.replay = readVoIncrements(opt.vo_replay);
    vo.replaying = true;
  }

  hal::sim::Simulator blind_sim(benchSim(base, opt, target_m, false));
  const est::EstimationConfig estimation =
      opt.pipeline_defaults ? base.estimation : matchedConfig(base.estimation, blind_sim);
  const Eigen::Isometry3d T_start = blind_sim.T_world_robot(hal::Time{});
  std::vector<Combination> blind;
  blind.push_back(makeCombination("wheel", estimation, false, false, T_start, checkpoints.size()));
  blind.push_back(makeCombination("wheel+imu", estimation, true, false, T_start, checkpoints.size()));
  runPass(blind_sim, blind, checkpoints, target_m, trace.get(), nullptr);

  hal::sim::Simulator camera_sim(benchSim(base, opt, vo_target_m, !vo.replaying));
  vo.T_robot_camera = camera_sim.T_robot_camera();
  std::vector<Combination> seeing;
  seeing.push_back(makeCombination("wheel+imu+vo", estimation, true, true, T_start, checkpoints.size()));
  runPass(camera_sim, seeing, checkpoints, vo_target_m, trace.get(), &vo);

  std::vector<Combination> all = std::move(blind);
  for (auto& k : seeing) all.push_back(std::move(k));
  nlohmann::json j = toJson(all, checkpoints, opt.camera_rate_hz);
  j["vo_replayed"] = vo.replaying;
  j["vo_error"] = vo.stats.toJson();
  if (opt.json)
    std::cout << j.dump(2) << "\n";
  else
    printText(j);
}

}  // namespace

void addBenchEstimationCommand(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("estimation",
                                   "EKF drift (wheel; wheel+IMU; wheel+IMU+VO) over 200 m, 1 km and the full simulated "
                                   "ring, NEES consistency, EKF and VO speed");
  auto opt = std::make_shared<BenchOptions>();
  cmd->add_flag("--json", opt->json, "print the figures as JSON");
  cmd->add_option("--distance", opt->distance_m, "stop after this many metres (default: the full ring)")
      ->check(kPositive);
  cmd->add_option("--vo-distance", opt->vo_distance_m,
                  "stop the wheel+IMU+VO pass (the one rendering the camera) after this many metres")
      ->check(kPositive);
  cmd->add_option("--camera-rate", opt->camera_rate_hz, "simulated camera (and VO) rate in Hz")
      ->check(CLI::Range(0.5, 30.0));
  cmd->add_option("--config", opt->config_file,
                  "YAML configuration: its estimation section (matched to the simulated robot's geometry, IMU and "
                  "mountings unless --pipeline-defaults) and its sim section (the world is always the ring)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--pipeline-defaults", opt->pipeline_defaults,
                "run the estimation section as it is (as the pipeline does), not matched to the simulator");
  cmd->add_option("--trace", opt->trace_csv, "write errors, sigmas, gyro bias and wheel calibration at 10 Hz (CSV)");
  cmd->add_option("--seed", opt->seed, "simulator seed");
  cmd->add_option("--vo-record", opt->vo_record, "write the camera pass's VO increments (CSV) for --vo-replay");
  cmd->add_option("--vo-replay", opt->vo_replay,
                  "feed VO increments recorded by --vo-record (same seed and camera settings) instead of rendering "
                  "the camera: the wheel+IMU+VO pass in seconds")
      ->check(CLI::ExistingFile);
  cmd->callback([opt] {
    try {
      runBench(*opt);
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(std::string("bench estimation: ") + e.what());
    } catch (const ConfigError& e) {
      throw CommandFailure(std::string("bench estimation: ") + e.what());
    }
  });
}

}  // namespace tslam::app::cli
