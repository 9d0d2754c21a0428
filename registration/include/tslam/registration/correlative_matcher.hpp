#pragma once
// Correlative scan matching for planar scans (Olson 2009; the branch-and-bound
// over a multi-resolution grid of Hess et al. 2016, "Real-time loop closure in
// 2D LIDAR SLAM", sections V-VI): an exhaustive search over a window of x, y
// and yaw for the pose that puts the source points on the target's most
// likely cells. It needs no initial guess inside a basin (ICP does): the
// window is as wide as the drift, and the best pose in it is found exactly at
// the grid's resolution. Its score (the mean cell probability under the
// source points, 0..1) says when nothing in the window fits: a match below
// min_score is "no reliable match", not a pose.
//
// Points are taken in the x-y plane of their frame (z ignored); poses are
// planar isometries (z = 0, yaw about z).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace tslam::registration {

struct CorrelativeMatcherConfig {
  double resolution_m = 0.05;  // the finest grid's cell
  int levels = 7;              // grids of 1, 2, 4, ... 2^(levels-1) cells for the bound
  double hit_sigma_m = 0.05;   // a target point's blur in the probability grid
  // Yaw step; 0: the step that moves the source's farthest point (its 95th
  // percentile range) by one cell (Hess et al. eq. 7).
  double angular_step_deg = 0.0;
  double min_score = 0.5;  // mean probability under the source points at the best pose
};

// Half-widths of the search around the guess.
struct SearchWindow {
  double x_m = 1.0;
  double y_m = 1.0;
  double yaw_deg = 10.0;
};

// A probability grid over the target's points: each cell the largest
// exp(-d^2 / 2 sigma^2) over the points d away (within 3 sigma), with grids of
// each coarser level holding the maximum over 2^h x 2^h finer cells from
// theirs (the bound of every pose they cover).
class ProbabilityGrid {
 public:
  // The grid spans the points with a margin of the coarsest level's block,
  // so that every block reaching into it lies inside.
  ProbabilityGrid(const std::vector<Eigen::Vector2d>& points_xy, double resolution_m, double hit_sigma_m, int levels);

  double resolution() const noexcept { return resolution_m_; }
  int levels() const noexcept { return static_cast<int>(grids_.size()); }
  // Cell of a position (may be outside the grid).
  Eigen::Vector2i cellOf(const Eigen::Vector2d& p) const;
  // The level's value at a cell: 0 outside the grid.
  float value(int level, int ix, int iy) const;

 private:
  double resolution_m_;
  Eigen::Vector2d origin_;  // position of cell (0, 0)'s corner
  int width_ = 0, height_ = 0;
  std::vector<std::vector<float>> grids_;  // level h: max over cells [ix, ix + 2^h) x [iy, iy + 2^h)
};

struct CorrelativeMatch {
  bool reliable = false;  // score >= min_score
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  double score = 0.0;        // mean probability at the best pose, 0..1 (0: none reached min_score)
  std::uint64_t scored = 0;  // candidate poses scored (all levels)
};

class CorrelativeScanMatcher {
 public:
  // The target grid is built once (a submap, a keyframe) and matched often.
  // Throws std::invalid_argument on a non-positive resolution or sigma, or
  // levels outside 1..16.
  CorrelativeScanMatcher(const std::vector<Eigen::Vector2d>& target_xy, CorrelativeMatcherConfig config);

  // The best planar pose of the source (its own frame's points) in the
  // target's frame, within `window` around T_guess (x, y and yaw of it).
  CorrelativeMatch match(const std::vector<Eigen::Vector2d>& source_xy, const Eigen::Isometry3d& T_guess,
                         const SearchWindow& window) const;

  const ProbabilityGrid& grid() const noexcept { return grid_; }

 private:
  CorrelativeMatcherConfig config_;
  ProbabilityGrid grid_;
};

// The x-y of 3D points (a planar scan's cloud).
std::vector<Eigen::Vector2d> planarPoints(const std::vector<Eigen::Vector3f>& points);

}  // namespace tslam::registration
