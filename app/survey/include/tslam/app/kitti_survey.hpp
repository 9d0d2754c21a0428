#pragma once
// A survey on a KITTI odometry sequence (`tunnelslam run --kitti DIR`) or a
// folder of scans (`--scans DIR`):
// LIDAR only, the motion from scan-to-scan matching with a constant-velocity
// guess (lidar_odometry.hpp), then the usual EKF, keyframes, SMS and graph.
// Writes poses_kitti.txt (every scan's optimised pose in the KITTI camera-0
// convention, as the benchmark's poses/NN.txt) and, where the sequence has
// its poses.txt, the KITTI metric (kitti.json, and the survey's error against it).
// sim --kitti-out writes a simulated survey in the same form.
#include <filesystem>
#include <optional>

#include "tslam/app/config.hpp"
#include "tslam/app/kitti_metric.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/hal/sim/sim_config.hpp"

namespace tslam::app {

// `config` for a LIDAR-only sequence: the scans' frame is the robot's, no
// deskewing (motion from the odometry poses), no doors.
Config lidarOnlyDefaults(Config config);
// `config` for a KITTI sequence: the Velodyne 1.73 m above the ground with
// the robot's axes (KITTI's velodyne frame), no deskewing (the scans carry
// no point times), no doors, the motion from the odometry poses.
Config kittiDefaults(Config config);

struct KittiRunOptions {
  std::filesystem::path config_file;    // laid over kittiDefaults, as for run --carmen
  std::optional<std::filesystem::path> ground_truth;  // default: DIR/poses.txt when present
};

struct KittiOutputs {
  std::filesystem::path poses;           // poses_kitti.txt
  std::optional<kitti::Metric> metric;   // with ground truth
};

SurveySummary runKittiSurvey(const Config& config, const std::filesystem::path& dir, const SurveyOptions& options,
                             const KittiRunOptions& run = {}, KittiOutputs* outputs = nullptr);

// `tunnelslam run --scans DIR`: a folder of PLY/PCD/KITTI-bin scans
// (scan_sequence.hpp) with lidarOnlyDefaults, then config_file over them;
// writes trajectory_scans.tum (every scan's pose) beside the usual outputs.
SurveySummary runScanFolderSurvey(const Config& config, const std::filesystem::path& dir,
                                  const SurveyOptions& options, const std::filesystem::path& config_file = {});

// The simulated survey of `sim` as a KITTI sequence in `dir`: velodyne/*.bin
// in a frame at the LIDAR with the robot's axes, times.txt, calib.txt (Tr:
// KITTI's camera axes), poses.txt (the ground truth); returns the scan count.
std::size_t writeKittiSequence(const hal::sim::SimConfig& sim, const std::filesystem::path& dir);

}  // namespace tslam::app
