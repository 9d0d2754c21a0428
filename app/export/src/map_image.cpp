#include "tslam/app/map_image.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace tslam::app {

namespace {

constexpr std::uint8_t kUnknownGrey = 205;  // the grey of ROS/GMapping maps

// Counts, per cell, the beams ending in it and those passing through it.
struct CellCounts {
  cv::Mat hits, passes;  // CV_32S
};

void traceBeam(cv::Mat& passes, cv::Point from, cv::Point to) {
  cv::LineIterator it(passes, from, to, 8);
  for (int i = 0; i + 1 < it.count; ++i, ++it) ++*reinterpret_cast<std::int32_t*>(*it);  // all but the end cell
}

cv::Mat shade(const CellCounts& counts, bool traced) {
  cv::Mat grey(counts.hits.size(), CV_8UC1);
  for (int row = 0; row < grey.rows; ++row) {
    for (int col = 0; col < grey.cols; ++col) {
      const double hits = counts.hits.at<std::int32_t>(row, col);
      const double total = hits + counts.passes.at<std::int32_t>(row, col);
      if (total == 0) {
        grey.at<std::uint8_t>(row, col) = traced ? kUnknownGrey : 255;
        continue;
      }
      grey.at<std::uint8_t>(row, col) = static_cast<std::uint8_t>(std::lround(255.0 * (1.0 - hits / total)));
    }
  }
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

}  // namespace

cv::Point MapImage::pixelOf(double x_m, double y_m) const {
  return {static_cast<int>(std::floor((x_m - origin_x_m) / resolution_m)),
          static_cast<int>(std::floor((origin_y_m - y_m) / resolution_m))};
}

void MapImageBuilder::addScan(const Eigen::Isometry3d& T_world_sensor,
                              const std::vector<Eigen::Vector3f>& points_sensor) {
  ScanSpan span{T_world_sensor.translation().head<2>(), points_world_.size(), 0};
  for (const Eigen::Vector3f& p : points_sensor) {
    const Eigen::Vector3d p_world = T_world_sensor * p.cast<double>();
    if (!p_world.allFinite() || p_world.z() < options_.min_z_m || p_world.z() > options_.max_z_m) continue;
    points_world_.push_back(p_world.head<2>());
  }
  span.end = points_world_.size();
  scans_.push_back(span);
}

void MapImageBuilder::addScan(const Eigen::Isometry3d& T_world_sensor, const hal::LidarScan& scan) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(scan.points.size());
  for (const hal::LidarPoint& p : scan.points) points.emplace_back(p.x, p.y, p.z);
  addScan(T_world_sensor, points);
}

MapImage MapImageBuilder::render() const {
  if (scans_.empty()) throw std::invalid_argument("map image: no scans were added");
  Eigen::AlignedBox2d bounds;
  for (const auto& p : points_world_) bounds.extend(p);
  for (const auto& s : scans_) bounds.extend(s.origin);
  const Eigen::Vector2d size = bounds.sizes() + Eigen::Vector2d::Constant(2.0 * options_.margin_m);
  MapImage image;
  image.resolution_m = std::max(options_.resolution_m, size.maxCoeff() / options_.max_side_px);
  image.origin_x_m = bounds.min().x() - options_.margin_m;
  image.origin_y_m = bounds.max().y() + options_.margin_m;
  constexpr double kRounding = 1e-9;  // 12 m / 5 cm is 240 cells, not 241
  const int cols = std::max(1, static_cast<int>(std::ceil(size.x() / image.resolution_m - kRounding)));
  const int rows = std::max(1, static_cast<int>(std::ceil(size.y() / image.resolution_m - kRounding)));
  CellCounts counts{cv::Mat::zeros(rows, cols, CV_32S), cv::Mat::zeros(rows, cols, CV_32S)};
  const cv::Rect inside(0, 0, cols, rows);
  std::vector<cv::Point> trajectory;
  for (const ScanSpan& scan : scans_) {
    const cv::Point origin = image.pixelOf(scan.origin.x(), scan.origin.y());
    trajectory.push_back(origin);
    for (std::size_t i = scan.begin; i < scan.end; ++i) {
      const cv::Point cell = image.pixelOf(points_world_[i].x(), points_world_[i].y());
      if (!inside.contains(cell)) continue;  // only on the far edge, by rounding
      ++counts.hits.at<std::int32_t>(cell);
      if (options_.trace_free_space) traceBeam(counts.passes, origin, cell);
    }
  }
  image.bgr = shade(counts, options_.trace_free_space);
  if (options_.draw_trajectory) {
    cv::polylines(image.bgr, trajectory, false, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    cv::circle(image.bgr, trajectory.front(), 4, cv::Scalar(0, 160, 0), cv::FILLED);
  }
  image.scans = scans_.size();
  image.points = points_world_.size();
  return image;
}

void writeMapImage(const std::filesystem::path& path, const MapImage& image) {
  bool written = false;
  try {
    written = !image.bgr.empty() && cv::imwrite(path.string(), image.bgr);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path.string() + ": cannot write the map image: " + e.what());
  }
  if (!written) throw std::runtime_error(path.string() + ": cannot write the map image");
}

}  // namespace tslam::app
