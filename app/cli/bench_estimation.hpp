#pragma once
// `bench estimation`'s per-combination results and their report (JSON and
// text); the run itself is cmd_bench_estimation.cpp.
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tslam/estimation/odometry.hpp"

namespace tslam::app::cli::bench_estimation {

namespace est = tslam::estimation;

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
  // NEES of the position and of the rotation alone (chi-square(3): mean 3).
  double nees_position_sum = 0, nees_rotation_sum = 0;
  double odometry_busy_s = 0;  // encoder + IMU processing
  double vo_busy_s = 0;        // camera processing (VO and its update)
  std::size_t imu_samples = 0, vo_frames = 0, vo_estimates = 0;
  double driven_m = 0, simulated_s = 0, wall_s = 0;  // of its pass
};

using Checkpoints = std::vector<std::pair<std::string, double>>;

nlohmann::json toJson(const std::vector<Combination>& combos, const Checkpoints& checkpoints, double camera_rate_hz);
void printText(const nlohmann::json& j);

}  // namespace tslam::app::cli::bench_estimation
