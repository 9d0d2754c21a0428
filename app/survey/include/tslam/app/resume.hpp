#pragma once
// Resuming a survey after the service restarted mid-way (docs/deployment.md,
// "Recovery"). While a survey runs, a checkpoint (resume.json) is written
// every service.checkpoint_interval_s of survey time, with the graph and the
// optimised trajectory so far. A restarted `tunnelslam run --resume` moves
// the interrupted segment's outputs to segments/<n>/ and starts the next
// segment from the checkpoint's last optimised pose: that pose becomes the
// fixed start vertex, and messages stamped before the checkpoint are skipped.
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>

#include "tslam/app/odometry_scale.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::app {

struct Checkpoint {
  int segment = 0;                                                  // 0 for the first run, +1 per resume
  hal::Time stamp{};                                                // the last keyframe's stamp
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();  // its optimised pose (GGO)
  std::size_t keyframes = 0;                                        // in this segment so far
  double distance_m = 0.0;           // travelled since the survey's start, over all segments
  std::string last_door;             // the last door anchored (any segment), empty if none
  OdometryScaleSums odometry_scale;  // the anchors' calibration so far (any segment)
  bool complete = false;             // the segment ended normally (source exhausted or a clean stop)
};

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::filesystem::path checkpointPath(const std::filesystem::path& out_dir);
// Written to a temporary file and renamed: a crash leaves the old or the new one, never half.
void writeCheckpoint(const std::filesystem::path& path, const Checkpoint& checkpoint);
// nullopt when there is no file; throws CheckpointError naming the file and field when it is malformed.
std::optional<Checkpoint> readCheckpoint(const std::filesystem::path& path);

// For `run --resume`: the checkpoint of an interrupted survey in out_dir
// (nullopt when there is none or the last segment completed), its segment's
// outputs moved to out_dir/segments/<segment>/.
std::optional<Checkpoint> prepareResume(const std::filesystem::path& out_dir);

// Every segment's optimised trajectory (segments/<n>/, each up to its
// checkpoint, then out_dir's own) as out_dir/trajectory_ggo_survey.tum.
// No-op without segments.
void writeSurveyTrajectory(const std::filesystem::path& out_dir);

}  // namespace tslam::app
