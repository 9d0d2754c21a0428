// tunnelslam bench estimation: open-chain drift of the EKF on the simulated
// ring for each sensor combination (wheel; wheel+IMU; wheel+IMU+VO), its
// consistency (NEES against chi-square bounds), and its speed.
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/estimation/odometry.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app::cli {

namespace {

namespace est = tslam::estimation;
using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDof = 6.0;  // pose NEES dimension
// Per-sample 95 % two-sided chi-square(6) interval.
constexpr double kChi2Low = 1.237, kChi2High = 14.449;

struct Drift {
  bool reached = false;
  double final_position_m = 0, max_position_m = 0, final_heading_deg = 0, max_heading_deg = 0;
};

struct Combination {
  std::string name;
  est::Odometry odometry;
  std::vector<Drift> drift;  // one per checkpoint
  double max_position_m = 0, max_heading_deg = 0;
  double nees_sum = 0;
  std::size_t nees_samples = 0, nees_inside = 0, nees_above = 0;
  double odometry_busy_s = 0;  // encoder + IMU processing
  double vo_busy_s = 0;        // camera processing (VO and its update)
  std::size_t vo_frames = 0, vo_estimates = 0;
};

double headingDeg(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)) * 180.0 / kPi; }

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

std::vector<Combination> makeCombinations(const est::EstimationConfig& c, const Eigen::Isometry3d& T_start,
                                          std::size_t checkpoints) {
  auto with = [&](bool imu, bool vo) {
    est::EstimationConfig x = c;
    x.ekf.gyro.enabled = x.ekf.gravity.enabled = imu;
    x.ekf.vo.enabled = vo;
    return x;
  };
  std::vector<Combination> out;
  out.push_back({"wheel", est::Odometry(with(false, false), T_start), {}});
  out.push_back({"wheel+imu", est::Odometry(with(true, false), T_start), {}});
  out.push_back({"wheel+imu+vo", est::Odometry(with(true, true), T_start), {}});
  for (auto& k : out) k.drift.resize(checkpoints);
  return out;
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
  const est::Vector6d e = est::logSE3(T_world_robot.inverse() * pose->T_odom_robot);
  const double value = e.dot(pose->covariance.ldlt().solve(e));
  if (!std::isfinite(value)) return;
  k.nees_sum += value;
  ++k.nees_samples;
  if (value >= kChi2Low && value <= kChi2High) ++k.nees_inside;
  if (value > kChi2High) ++k.nees_above;
}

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

using Checkpoints = std::vector<std::pair<std::string, double>>;

nlohmann::json toJson(const std::vector<Combination>& combos, const Checkpoints& checkpoints, std::size_t imu_samples,
                      double driven_m, double sim_s, double wall_s) {
  nlohmann::json j;
  j["driven_m"] = driven_m;
  j["simulated_s"] = sim_s;
  j["wall_s"] = wall_s;
  for (const auto& k : combos) {
    nlohmann::json c;
    c["name"] = k.name;
    for (std::size_t i = 0; i < checkpoints.size(); ++i) {
      const Drift& d = k.drift[i];
      nlohmann::json x{{"label", checkpoints[i].first}, {"distance_m", checkpoints[i].second}, {"reached", d.reached}};
      if (d.reached) {
        x["final_position_error_m"] = d.final_position_m;
        x["max_position_error_m"] = d.max_position_m;
        x["final_heading_error_deg"] = d.final_heading_deg;
        x["max_heading_error_deg"] = d.max_heading_deg;
      }
      c["drift"].push_back(x);
    }
    const double n = static_cast<double>(std::max<std::size_t>(k.nees_samples, 1));
    c["nees"] = {{"samples", k.nees_samples},
                 {"mean", k.nees_sum / n},
                 {"expected_mean", kDof},
                 {"fraction_in_95_interval", static_cast<double>(k.nees_inside) / n},
                 {"fraction_above_95_interval", static_cast<double>(k.nees_above) / n},
                 {"interval", {kChi2Low, kChi2High}}};
    const auto status = k.odometry.ekf().status();
    for (const auto& st : status)
      c["sensors"][est::toString(st.id)] = {{"accepted", st.accepted}, {"gated", st.gated}, {"rejected", st.rejected}};
    const double us_per_imu = k.odometry_busy_s / static_cast<double>(std::max<std::size_t>(imu_samples, 1)) * 1e6;
    c["ekf_us_per_imu_sample"] = us_per_imu;  // includes the wheel updates between samples
    c["ekf_headroom_at_200hz"] = 5000.0 / us_per_imu;
    if (k.vo_frames > 0) {
      c["vo_frames"] = k.vo_frames;
      c["vo_estimates"] = k.vo_estimates;
      c["vo_ms_per_frame"] = k.vo_busy_s / static_cast<double>(k.vo_frames) * 1e3;
    }
    j["combinations"].push_back(c);
  }
  return j;
}

void printText(const nlohmann::json& j) {
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "EKF open-chain drift on the simulated ring: " << j["driven_m"].get<double>() << " m driven in "
            << j["simulated_s"].get<double>() << " s simulated (" << j["wall_s"].get<double>() << " s wall)\n";
  std::cout << std::left << std::setw(14) << "combination" << std::setw(11) << "distance" << std::right << std::setw(12)
            << "final pos m" << std::setw(10) << "max pos m" << std::setw(13) << "final hdg deg" << std::setw(12)
            << "max hdg deg"
            << "\n";
  for (const auto& c : j["combinations"]) {
    for (const auto& d : c["drift"]) {
      std::cout << std::left << std::setw(14) << c["name"].get<std::string>() << std::setw(11)
                << d["label"].get<std::string>() << std::right;
      if (!d["reached"].get<bool>()) {
        std::cout << std::setw(12) << "not reached"
                  << "\n";
        continue;
      }
      std::cout << std::setw(12) << d["final_position_error_m"].get<double>() << std::setw(10)
                << d["max_position_error_m"].get<double>() << std::setw(13)
                << d["final_heading_error_deg"].get<double>() << std::setw(12)
                << d["max_heading_error_deg"].get<double>() << "\n";
    }
  }
  std::cout << "\nNEES of the 6-dof pose (1 Hz samples after 10 s; chi-square(6): mean 6, 95 % interval [" << kChi2Low
            << ", " << kChi2High << "])\n";
  for (const auto& c : j["combinations"]) {
    const auto& n = c["nees"];
    std::cout << std::left << std::setw(14) << c["name"].get<std::string>() << std::right << " mean " << std::setw(9)
              << n["mean"].get<double>() << "  in interval " << std::setw(6)
              << 100 * n["fraction_in_95_interval"].get<double>() << " %  above " << std::setw(6)
              << 100 * n["fraction_above_95_interval"].get<double>() << " %  (" << n["samples"].get<std::size_t>()
              << " samples)\n";
  }
  std::cout << "\nThroughput\n";
  for (const auto& c : j["combinations"]) {
    std::cout << std::left << std::setw(14) << c["name"].get<std::string>() << std::right << " EKF "
              << c["ekf_us_per_imu_sample"].get<double>() << " us per IMU sample (headroom at 200 Hz: x"
              << std::setprecision(0) << c["ekf_headroom_at_200hz"].get<double>() << std::setprecision(3) << ")";
    if (c.contains("vo_frames"))
      std::cout << "; VO " << c["vo_ms_per_frame"].get<double>() << " ms per frame, "
                << c["vo_estimates"].get<std::size_t>() << " estimates of " << c["vo_frames"].get<std::size_t>()
                << " frames";
    std::cout << "\n";
  }
}

struct BenchOptions {
  bool json = false;
  double distance_m = 0;  // 0: the full ring
  std::uint64_t seed = 1;
};

void runBench(const BenchOptions& opt) {
  Config config;
  hal::sim::SimConfig& sc = config.sim;
  sc.world = "ring";
  sc.seed = opt.seed;
  sc.lidar.enabled = false;
  sc.radiation.enabled = false;
  const double ring_m = sc.ring.circumference_m;
  const double target_m = opt.distance_m > 0 ? opt.distance_m : ring_m;
  // Cruise time plus stops and margin; the run stops once target_m is driven.
  sc.duration_s = target_m / sc.trajectory.speed_m_s * 1.25 + 120.0;
  hal::sim::Simulator sim(sc);
  const Checkpoints checkpoints{{"200 m", 200.0}, {"1 km", 1000.0}, {"full ring", ring_m}};

  const est::EstimationConfig estimation = matchedConfig(config.estimation, sim);
  auto combos = makeCombinations(estimation, sim.T_world_robot(hal::Time{}), checkpoints.size());
  const double start_m = sim.trajectory().routeDistance(hal::Time{});
  std::size_t imu_samples = 0, next_checkpoint = 0;
  double next_eval_s = 1.0, driven_m = 0, last_stamp_s = 0;
  const auto wall_start = Clock::now();
  while (auto message = sim.next()) {
    const bool is_imu = std::holds_alternative<hal::ImuSample>(*message);
    const bool is_camera = std::holds_alternative<hal::RgbdFrame>(*message);
    if (!is_imu && !is_camera && !std::holds_alternative<hal::EncoderTicks>(*message)) continue;
    for (auto& k : combos) {
      const auto t0 = Clock::now();
      k.odometry.process(*message);
      const double busy = seconds(Clock::now() - t0);
      if (is_camera) {
        k.vo_busy_s += busy;
        if (k.odometry.config().ekf.vo.enabled) {
          ++k.vo_frames;
          if (k.odometry.lastVo().increment) ++k.vo_estimates;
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
    if (last_stamp_s >= next_eval_s) {
      for (auto& k : combos) evaluate(k, T_world_robot, last_stamp_s > 10.0);
      next_eval_s += 1.0;
    }
    while (next_checkpoint < checkpoints.size() && driven_m >= checkpoints[next_checkpoint].second) {
      for (auto& k : combos) recordCheckpoint(k, next_checkpoint, T_world_robot);
      reportProgress(combos, next_checkpoint, checkpoints[next_checkpoint].first, seconds(Clock::now() - wall_start));
      ++next_checkpoint;
    }
    if (driven_m >= target_m) break;
  }
  const double wall_s = seconds(Clock::now() - wall_start);
  const nlohmann::json j = toJson(combos, checkpoints, imu_samples, driven_m, last_stamp_s, wall_s);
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
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opt->seed, "simulator seed");
  cmd->callback([opt] {
    try {
      runBench(*opt);
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(std::string("bench estimation: ") + e.what());
    }
  });
}

}  // namespace tslam::app::cli
