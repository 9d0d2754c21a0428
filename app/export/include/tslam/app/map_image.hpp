#pragma once
// A top-view picture of a run: every scan's points at its pose, rendered as
// an occupancy-style grid (grey unknown, white seen free, black hit) with the
// trajectory on top, so a person can see whether walls are straight and
// corridors close. Works for planar scans and for 3D clouds (a height band).
#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "tslam/hal/messages.hpp"

namespace tslam::app {

struct MapImageOptions {
  double resolution_m = 0.05;  // cell size (finer than a wall's thickness indoors)
  double margin_m = 1.0;       // around the points and poses
  int max_side_px = 8000;      // the resolution coarsens so that no side exceeds this
  // Points outside this band of world z are left out (a 3D cloud's floor and ceiling).
  double min_z_m = -std::numeric_limits<double>::infinity();
  double max_z_m = std::numeric_limits<double>::infinity();
  // Trace each beam from the sensor to its point, marking the cells it crosses as
  // seen free; a cell's darkness is then hits / (hits + crossings).
  bool trace_free_space = true;
  bool draw_trajectory = true;  // sensor positions joined in red, the start in green
};

// The rendered picture and its placement: pixel (col, row) covers world
// x = origin_x + (col + 0.5) * resolution, y = origin_y - (row + 0.5) * resolution.
struct MapImage {
  cv::Mat bgr;  // CV_8UC3
  double resolution_m = 0.0;
  double origin_x_m = 0.0;  // left edge
  double origin_y_m = 0.0;  // top edge
  std::size_t scans = 0, points = 0;
  // The pixel (col, row) of a world point; may be outside the picture.
  cv::Point pixelOf(double x_m, double y_m) const;
};

class MapImageBuilder {
 public:
  explicit MapImageBuilder(MapImageOptions options = {}) : options_(options) {}
  // points_sensor in the sensor frame; T_world_sensor = T_world_robot * T_robot_sensor.
  void addScan(const Eigen::Isometry3d& T_world_sensor, const std::vector<Eigen::Vector3f>& points_sensor);
  void addScan(const Eigen::Isometry3d& T_world_sensor, const hal::LidarScan& scan);
  // Throws std::invalid_argument when nothing was added.
  MapImage render() const;

 private:
  struct ScanSpan {
    Eigen::Vector2d origin;
    std::size_t begin, end;
  };
  MapImageOptions options_;
  std::vector<Eigen::Vector2d> points_world_;
  std::vector<ScanSpan> scans_;
};

// Writes the picture (PNG by the extension); throws std::runtime_error naming
// the path if it cannot be written.
void writeMapImage(const std::filesystem::path& path, const MapImage& image);

}  // namespace tslam::app
