#pragma once
// The KITTI odometry benchmark's metric (Geiger et al., CVPR 2012, and its
// devkit's evaluate_odometry): for every 10th frame and each segment length
// of 100, 200, ..., 800 m along the ground truth's path, the relative pose
// error between that frame and the first frame at least that far on,
// translation as a percentage of the length, rotation in deg per 100 m,
// averaged over all segments. Pose files: one 3x4 row-major [R|t] a line,
// frame i on line i (the benchmark's poses/NN.txt).
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

namespace tslam::app::kitti {

std::vector<Eigen::Isometry3d> readPoses(const std::filesystem::path& path);
// Throws std::runtime_error naming source:line for a line without 12 numbers.
std::vector<Eigen::Isometry3d> parsePoses(const std::string& text, const std::string& source);
void writePoses(const std::filesystem::path& path, const std::vector<Eigen::Isometry3d>& poses);

struct LengthError {
  double length_m = 0.0;
  std::size_t segments = 0;
  double translation_percent = 0.0;
  double rotation_deg_per_100m = 0.0;
};

struct Metric {
  std::size_t segments = 0;  // 0: the path is shorter than the shortest length
  double translation_percent = 0.0;
  double rotation_deg_per_100m = 0.0;
  std::vector<LengthError> by_length;  // lengths with at least one segment
};

// truth and estimate frame by frame (equal sizes, else std::invalid_argument).
Metric metric(const std::vector<Eigen::Isometry3d>& truth, const std::vector<Eigen::Isometry3d>& estimate,
              const std::vector<double>& lengths_m = {100, 200, 300, 400, 500, 600, 700, 800},
              std::size_t frame_step = 10);

std::string formatMetric(const Metric& m);

}  // namespace tslam::app::kitti
