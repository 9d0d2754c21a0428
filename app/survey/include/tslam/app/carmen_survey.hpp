#pragma once
// A survey on a CARMEN laser log (`tunnelslam run --carmen LOG`): the log's
// wheel odometry and front laser through the same pipeline as any run, with
// the planar defaults of a 2D scanner (planarDefaults), then a pose for every
// scan (scan_poses.hpp) and a map image.
//
// Planar mode: the graph stays 6-DoF (same optimiser, edges and fault rules as
// in 3D) with the out-of-plane parts strongly constrained: normals are fitted
// in the scan plane, so ICP constrains x, y and yaw only and flags z, roll and
// pitch as degenerate, where every match takes the odometry increment (z = 0,
// level); odometry edges carry the increment's information there, neighbour
// edges none; each keyframe's roll/pitch prior (the EKF's, held level by the
// planar odometry) has the 0.1 deg floor; rule (d) still rejects tilted matches.
#include <Eigen/Geometry>
#include <filesystem>

#include "tslam/app/config.hpp"
#include "tslam/app/scan_poses.hpp"
#include "tslam/app/survey.hpp"

namespace tslam::app {

// `config` with the planar defaults of an indoor 2D laser robot: the laser's
// mounting, keyframes every 0.5 m or 10 deg, planar normals, 5 cm voxels,
// 0.3 m correspondences, neighbours within 5 m, a level start and odometry
// held level, no doors, no deskew (a 2D scan has no point times).
Config planarDefaults(Config config, const Eigen::Isometry3d& T_robot_laser);

// How the log is replayed.
struct CarmenReplayOptions {
  // hal::carmen::CarmenSourceConfig::retime_window_lines: stamps re-estimated
  // in file order (0: the logged stamps).
  std::size_t retime_window_lines = 25;
  // The run's --config file, laid again over the planar defaults: what the
  // file sets wins over them (empty: the defaults replace those fields).
  std::filesystem::path config_file;
};

// What the post-pass added to the run's folder.
struct CarmenOutputs {
  ScanPlacementStats scans;
  std::size_t scans_at_duplicate_stamp = 0;   // logged at an earlier scan's stamp: no pose of their own
  std::filesystem::path trajectory;           // trajectory_ggo.tum: every scan at its logged stamp
  std::filesystem::path keyframe_trajectory;  // trajectory_ggo_keyframes.tum: what runSurvey wrote
  std::filesystem::path map_image;            // map.png: every scan at its pose
  std::filesystem::path odometry_map_image;   // map_odometry.png: the same on raw odometry
};

// Runs the survey on the log with planarDefaults over `config`, then
// replay.config_file over those, and the post-pass, writing
// carmen.json beside summary.json. Throws hal::carmen::CarmenLogError when
// the log cannot be read at all.
SurveySummary runCarmenSurvey(const Config& config, const std::filesystem::path& log, const SurveyOptions& options,
                              const CarmenReplayOptions& replay = {}, CarmenOutputs* outputs = nullptr);

}  // namespace tslam::app
