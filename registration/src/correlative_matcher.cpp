#include "tslam/registration/correlative_matcher.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace tslam::registration {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

struct Candidate {
  int rotation = 0;      // index into the rotated scans
  int dx = 0, dy = 0;    // cell offset of the block's first corner
  int level = 0;         // the block covers 2^level x 2^level offsets
  double score = 0.0;    // its bound (level 0: its score)
};

// The source's points turned by each yaw of the window, at the guess's
// translation, as grid cells: a candidate adds only an integer offset.
struct RotatedScans {
  std::vector<double> yaw_rad;
  std::vector<std::vector<Eigen::Vector2i>> cells;
};

double angularStep(const std::vector<Eigen::Vector2d>& source, const CorrelativeMatcherConfig& config) {
  if (config.angular_step_deg > 0.0) return config.angular_step_deg * kDegToRad;
  std::vector<double> ranges;
  ranges.reserve(source.size());
  for (const auto& p : source) ranges.push_back(p.norm());
  const auto at = ranges.begin() + static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(ranges.size() - 1));
  std::nth_element(ranges.begin(), at, ranges.end());
  const double d = std::max(*at, 1.0);
  const double r = config.resolution_m;
  return std::acos(1.0 - r * r / (2.0 * d * d));
}

RotatedScans rotate(const ProbabilityGrid& grid, const std::vector<Eigen::Vector2d>& source,
                    const Eigen::Vector2d& t_guess, double yaw_guess, double half_window_rad, double step_rad) {
  RotatedScans out;
  const int n = static_cast<int>(std::ceil(half_window_rad / step_rad));
  for (int k = -n; k <= n; ++k) {
    const double yaw = yaw_guess + k * step_rad;
    const Eigen::Rotation2Dd R(yaw);
    std::vector<Eigen::Vector2i> cells;
    cells.reserve(source.size());
    for (const auto& p : source) cells.push_back(grid.cellOf(R * p + t_guess));
    out.yaw_rad.push_back(yaw);
    out.cells.push_back(std::move(cells));
  }
  return out;
}

double scoreOf(const ProbabilityGrid& grid, const RotatedScans& scans, const Candidate& c) {
  const auto& cells = scans.cells[static_cast<std::size_t>(c.rotation)];
  double sum = 0.0;
  for (const auto& cell : cells) sum += grid.value(c.level, cell.x() + c.dx, cell.y() + c.dy);
  return cells.empty() ? 0.0 : sum / static_cast<double>(cells.size());
}

// Depth first, best bound first; a branch whose bound is not above the best
// leaf so far (or min_score) cannot hold a better pose (Hess et al. alg. 3).
class BranchAndBound {
 public:
  BranchAndBound(const ProbabilityGrid& grid, const RotatedScans& scans, int max_dx, int max_dy)
      : grid_(grid), scans_(scans), max_dx_(max_dx), max_dy_(max_dy) {}

  void search(std::vector<Candidate> candidates) {
    for (auto& c : candidates) c.score = scoreOf(grid_, scans_, c), ++scored;
    std::sort(candidates.begin(), candidates.end(),
              [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    for (const Candidate& c : candidates) {
      if (c.score <= best_score) return;
      if (c.level == 0) {
        best = c, best_score = c.score, found = true;
        continue;
      }
      const int half = 1 << (c.level - 1);
      std::vector<Candidate> children;
      for (int ox : {0, half})
        for (int oy : {0, half})
          if (c.dx + ox <= max_dx_ && c.dy + oy <= max_dy_)
            children.push_back({c.rotation, c.dx + ox, c.dy + oy, c.level - 1, 0.0});
      search(std::move(children));
    }
  }

  Candidate best;
  double best_score = 0.0;
  bool found = false;
  std::uint64_t scored = 0;

 private:
  const ProbabilityGrid& grid_;
  const RotatedScans& scans_;
  int max_dx_, max_dy_;
};

}  // namespace

ProbabilityGrid::ProbabilityGrid(const std::vector<Eigen::Vector2d>& points_xy, double resolution_m,
                                 double hit_sigma_m, int levels)
    : resolution_m_(resolution_m) {
  const int block = 1 << (levels - 1);
  const double margin = block * resolution_m + 3.0 * hit_sigma_m + resolution_m;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  if (!points_xy.empty()) {
    lo = hi = points_xy.front();
    for (const auto& p : points_xy) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  origin_ = lo - Eigen::Vector2d::Constant(margin);
  width_ = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * margin) / resolution_m)) + 1;
  height_ = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * margin) / resolution_m)) + 1;
  const auto size = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  grids_.assign(1, std::vector<float>(size, 0.0f));
  auto& fine = grids_[0];
  const int reach = static_cast<int>(std::ceil(3.0 * hit_sigma_m / resolution_m));
  for (const auto& p : points_xy) {
    const Eigen::Vector2i c = cellOf(p);
    for (int iy = c.y() - reach; iy <= c.y() + reach; ++iy)
      for (int ix = c.x() - reach; ix <= c.x() + reach; ++ix) {
        const Eigen::Vector2d centre = origin_ + (Eigen::Vector2d(ix, iy) + Eigen::Vector2d::Constant(0.5)) * resolution_m;
        const double d2 = (centre - p).squaredNorm();
        auto& cell = fine[static_cast<std::size_t>(iy) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(ix)];
        cell = std::max(cell, static_cast<float>(std::exp(-d2 / (2.0 * hit_sigma_m * hit_sigma_m))));
      }
  }
  // Level h from level h-1: the block [x, x + 2^h) is four blocks of 2^(h-1).
  for (int h = 1; h < levels; ++h) {
    const int half = 1 << (h - 1);
    std::vector<float> coarse(size, 0.0f);
    for (int iy = 0; iy < height_; ++iy)
      for (int ix = 0; ix < width_; ++ix)
        coarse[static_cast<std::size_t>(iy) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(ix)] =
            std::max({value(h - 1, ix, iy), value(h - 1, ix + half, iy), value(h - 1, ix, iy + half),
                      value(h - 1, ix + half, iy + half)});
    grids_.push_back(std::move(coarse));
  }
}

Eigen::Vector2i ProbabilityGrid::cellOf(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d c = (p - origin_) / resolution_m_;
  return {static_cast<int>(std::floor(c.x())), static_cast<int>(std::floor(c.y()))};
}

float ProbabilityGrid::value(int level, int ix, int iy) const {
  if (ix < 0 || iy < 0 || ix >= width_ || iy >= height_) return 0.0f;
  return grids_[static_cast<std::size_t>(level)]
               [static_cast<std::size_t>(iy) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(ix)];
}

CorrelativeScanMatcher::CorrelativeScanMatcher(const std::vector<Eigen::Vector2d>& target_xy,
                                               CorrelativeMatcherConfig config)
    : config_(config),
      grid_((config.resolution_m > 0.0 && config.hit_sigma_m > 0.0 && config.levels >= 1 && config.levels <= 16)
                ? ProbabilityGrid(target_xy, config.resolution_m, config.hit_sigma_m, config.levels)
                : throw std::invalid_argument("correlative matcher: resolution_m and hit_sigma_m must be > 0, levels "
                                              "in 1..16")) {}

CorrelativeMatch CorrelativeScanMatcher::match(const std::vector<Eigen::Vector2d>& source_xy,
                                               const Eigen::Isometry3d& T_guess, const SearchWindow& window) const {
  CorrelativeMatch out;
  if (source_xy.empty()) return out;
  const Eigen::Vector2d t_guess = T_guess.translation().head<2>();
  const double yaw_guess = std::atan2(T_guess.linear()(1, 0), T_guess.linear()(0, 0));
  const RotatedScans scans = rotate(grid_, source_xy, t_guess, yaw_guess, std::max(window.yaw_deg, 0.0) * kDegToRad,
                                    angularStep(source_xy, config_));
  const double r = config_.resolution_m;
  const int max_dx = static_cast<int>(std::ceil(std::max(window.x_m, 0.0) / r));
  const int max_dy = static_cast<int>(std::ceil(std::max(window.y_m, 0.0) / r));
  // The coarsest blocks tiling the offsets [-max, max] in both axes, every yaw.
  const int top = grid_.levels() - 1, block = 1 << top;
  std::vector<Candidate> roots;
  for (int k = 0; k < static_cast<int>(scans.yaw_rad.size()); ++k)
    for (int dx = -max_dx; dx <= max_dx; dx += block)
      for (int dy = -max_dy; dy <= max_dy; dy += block) roots.push_back({k, dx, dy, top, 0.0});
  BranchAndBound search(grid_, scans, max_dx, max_dy);
  search.best_score = config_.min_score;
  search.search(std::move(roots));
  out.scored = search.scored;
  if (!search.found) return out;
  const Candidate& best = search.best;
  out.reliable = true;
  out.score = best.score;
  out.T_target_source.translation() << t_guess.x() + best.dx * r, t_guess.y() + best.dy * r, 0.0;
  out.T_target_source.linear() =
      Eigen::AngleAxisd(scans.yaw_rad[static_cast<std::size_t>(best.rotation)], Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  return out;
}

std::vector<Eigen::Vector2d> planarPoints(const std::vector<Eigen::Vector3f>& points) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x(), p.y());
  return out;
}

}  // namespace tslam::registration
