#pragma once
// The reconstruction: every keyframe's cloud (robot frame, on disk) placed at
// its optimised pose, merged and voxel-downsampled, with the robot's poses as
// red points, written as a PLY that CloudCompare, MeshLab and Open3D read.
#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "tslam/app/evaluation.hpp"
#include "tslam/app/map_image.hpp"
#include "tslam/registration/point_cloud.hpp"

namespace tslam::app::exports {

struct ReconstructionOptions {
  double voxel_m = 0.10;               // voxel edge of the merged map
  std::size_t merge_batch = 64;        // keyframes merged before an intermediate downsampling (bounds memory)
  double pose_marker_radius_m = 0.08;  // each pose is a small sphere of red points
  // Robot-frame height band of the points drawn in the top view (floor and
  // ceiling left out).
  double top_view_min_z_m = 0.3;
  double top_view_max_z_m = 2.2;
};

struct Reconstruction {
  registration::PointCloud cloud;            // world frame, with intensities
  std::vector<Eigen::Vector3f> pose_points;  // world frame, the red markers
  std::size_t keyframes = 0, points_read = 0;
};

// cloud_files[i] holds keyframe i's cloud in the robot frame, posed by
// T_world_robot[i]. The points in the top-view band also go to `top_view`
// (if given). Throws ExportError naming a missing or unreadable file.
Reconstruction mergeKeyframeClouds(const std::vector<std::filesystem::path>& cloud_files,
                                   const eval::Trajectory& T_world_robot, const ReconstructionOptions& options,
                                   MapImageBuilder* top_view = nullptr);

// Binary little-endian PLY: float x y z, uchar red green blue, float intensity.
// Cloud points are grey by intensity, pose points red (intensity 0).
void writeReconstructionPly(const std::filesystem::path& path, const Reconstruction& reconstruction);

}  // namespace tslam::app::exports
