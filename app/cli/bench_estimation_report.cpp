#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "bench_estimation.hpp"
#include "vo_record.hpp"
#include "tslam/geometry/rotation.hpp"

namespace tslam::app::cli::bench_estimation {

namespace {
using geometry::kRadToDeg;
constexpr double kDof = 6.0;  // pose NEES dimension
// Per-sample 95 % two-sided chi-square(6) interval.
constexpr double kChi2Low = 1.237, kChi2High = 14.449;
}  // namespace

nlohmann::json toJson(const std::vector<Combination>& combos, const Checkpoints& checkpoints, double camera_rate_hz) {
  nlohmann::json j;
  j["camera_rate_hz"] = camera_rate_hz;
  for (const auto& k : combos) {
    nlohmann::json c;
    c["name"] = k.name;
    c["driven_m"] = k.driven_m;
    c["simulated_s"] = k.simulated_s;
    c["pass_wall_s"] = k.wall_s;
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
                 {"position_mean", k.nees_position_sum / n},
                 {"rotation_mean", k.nees_rotation_sum / n},
                 {"fraction_in_95_interval", static_cast<double>(k.nees_inside) / n},
                 {"fraction_above_95_interval", static_cast<double>(k.nees_above) / n},
                 {"interval", {kChi2Low, kChi2High}}};
    const auto status = k.odometry.ekf().status();
    for (const auto& st : status)
      c["sensors"][est::toString(st.id)] = {{"accepted", st.accepted}, {"gated", st.gated}, {"rejected", st.rejected}};
    const double us_per_imu = k.odometry_busy_s / static_cast<double>(std::max<std::size_t>(k.imu_samples, 1)) * 1e6;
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

// Per axis: translation in mm, rotation in mdeg (per increment), bias per metre driven.
namespace {

// VO's error per increment against the truth, as a table.
void printVoError(const nlohmann::json& e) {
  if (!e.contains("moving_mean_per_increment")) return;
  std::cout << "\nVO error per increment against the truth, robot frame (" << e["moving_increments"].get<std::size_t>()
            << " moving increments, " << e["moving_mean_distance_m"].get<double>() << " m each; "
            << e["still_increments"].get<std::size_t>() << " still); NEES mean " << e["nees_mean"].get<double>()
            << " (chi-square(6) mean 6)\n";
  const char* axis[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  auto scaled = [](const nlohmann::json& v, int i) { return v[i].get<double>() * (i < 3 ? 1e3 : 1e3 * kRadToDeg); };
  std::cout << std::left << std::setw(7) << "axis" << std::right << std::setw(10) << "mean" << std::setw(10) << "sd"
            << std::setw(14) << "sd of means" << std::setw(13) << "if white" << std::setw(16) << "bias per m"
            << "   (mm or mdeg per increment; bias in mm/m or mdeg/m)\n";
  for (int i = 0; i < 6; ++i) {
    std::cout << std::left << std::setw(7) << axis[i] << std::right << std::setw(10)
              << scaled(e["moving_mean_per_increment"], i) << std::setw(10) << scaled(e["moving_sd_per_increment"], i);
    if (e.contains("block_means_sd"))
      std::cout << std::setw(14) << scaled(e["block_means_sd"], i) << std::setw(13)
                << scaled(e["moving_sd_per_increment"], i) / std::sqrt(static_cast<double>(cli::VoErrorStats::kVoBlock));
    else
      std::cout << std::setw(27) << "";
    std::cout << std::setw(16) << scaled(e["bias_per_metre"], i) << "\n";
  }
}

}  // namespace

void printText(const nlohmann::json& j) {
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "EKF open-chain drift on the simulated ring (camera " << j["camera_rate_hz"].get<double>() << " Hz)\n";
  for (const auto& c : j["combinations"])
    std::cout << "  " << std::left << std::setw(14) << c["name"].get<std::string>() << std::right
              << c["driven_m"].get<double>() << " m driven in " << c["simulated_s"].get<double>()
              << " s simulated (pass: " << c["pass_wall_s"].get<double>() << " s wall)\n";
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
              << " samples); position alone " << n["position_mean"].get<double>() << ", rotation alone "
              << n["rotation_mean"].get<double>() << " (chi-square(3) mean 3)\n";
  }
  printVoError(j["vo_error"]);
  std::cout << "\nThroughput" << (j["vo_replayed"].get<bool>() ? " (VO replayed: its time is the EKF update only)" : "")
            << "\n";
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

}  // namespace tslam::app::cli::bench_estimation
