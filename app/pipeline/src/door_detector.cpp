#include "tslam/app/door_detector.hpp"

#include <algorithm>
#include <cmath>

namespace tslam::app {

namespace {

struct Band {
  std::vector<Eigen::Vector3f> points;  // inside the search volume
};

Band searchVolume(const std::vector<Eigen::Vector3f>& points_robot, const DoorConfig& c) {
  Band band;
  for (const auto& p : points_robot)
    if (p.x() >= c.min_range_m && p.x() <= c.max_range_m && std::abs(p.y()) <= c.half_width_m &&
        p.z() >= c.min_height_m && p.z() <= c.max_height_m)
      band.points.push_back(p);
  return band;
}

// Fraction of the lateral band's 10 cm cells holding at least one point.
double lateralCoverage(const std::vector<Eigen::Vector3f>& wall, double half_width_m) {
  constexpr double kCell = 0.1;
  const int cells = static_cast<int>(std::ceil(2 * half_width_m / kCell));
  std::vector<char> hit(static_cast<std::size_t>(cells), 0);
  for (const auto& p : wall) {
    const int i = std::clamp(static_cast<int>((p.y() + half_width_m) / kCell), 0, cells - 1);
    hit[static_cast<std::size_t>(i)] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / cells;
}

// Least-squares line x = a + b*y through the wall points.
Eigen::Vector2d fitWallLine(const std::vector<Eigen::Vector3f>& wall) {
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (const auto& p : wall) {
    const Eigen::Vector2d row(1.0, p.y());
    A += row * row.transpose();
    rhs += row * p.x();
  }
  return A.ldlt().solve(rhs);
}

// Centre of the widest lateral gap among wall points below the lintel: the
// opening. Falls back to 0 when no gap is seen.
double openingCentre(const std::vector<Eigen::Vector3f>& wall, double half_width_m, double lintel_z) {
  std::vector<double> ys;
  for (const auto& p : wall)
    if (p.z() < lintel_z) ys.push_back(p.y());
  if (ys.size() < 2) return 0.0;
  std::sort(ys.begin(), ys.end());
  ys.insert(ys.begin(), -half_width_m);
  ys.push_back(half_width_m);
  double best_gap = 0.0, centre = 0.0;
  for (std::size_t i = 1; i < ys.size(); ++i)
    if (ys[i] - ys[i - 1] > best_gap) {
      best_gap = ys[i] - ys[i - 1];
      centre = 0.5 * (ys[i] + ys[i - 1]);
    }
  return centre;
}

}  // namespace

std::optional<DoorObservation> detectDoor(const std::vector<Eigen::Vector3f>& points_robot, const DoorConfig& c) {
  const Band band = searchVolume(points_robot, c);
  if (band.points.size() < static_cast<std::size_t>(c.min_points)) return std::nullopt;

  // Depth histogram; a cross wall is a peak. Two adjacent bins are merged so
  // a wall on a bin boundary (or slightly askew) is not split.
  const int bins = static_cast<int>(std::ceil((c.max_range_m - c.min_range_m) / c.bin_m)) + 1;
  std::vector<std::vector<std::size_t>> members(static_cast<std::size_t>(bins));
  for (std::size_t i = 0; i < band.points.size(); ++i)
    members[static_cast<std::size_t>((band.points[i].x() - c.min_range_m) / c.bin_m)].push_back(i);

  std::optional<DoorObservation> best;
  for (int b = 0; b + 1 < bins; ++b) {
    const auto& m0 = members[static_cast<std::size_t>(b)];
    const auto& m1 = members[static_cast<std::size_t>(b + 1)];
    if (m0.size() + m1.size() < static_cast<std::size_t>(c.min_points)) continue;
    std::vector<Eigen::Vector3f> wall;
    for (auto i : m0) wall.push_back(band.points[i]);
    for (auto i : m1) wall.push_back(band.points[i]);
    const double coverage = lateralCoverage(wall, c.half_width_m);
    if (coverage < c.min_coverage) continue;
    if (best && coverage <= best->coverage) continue;
    // Both sides of the path must be walled (a cabinet on one side is not a door).
    const auto left = std::count_if(wall.begin(), wall.end(), [](const auto& p) { return p.y() > 0.3f; });
    const auto right = std::count_if(wall.begin(), wall.end(), [](const auto& p) { return p.y() < -0.3f; });
    if (left < 5 || right < 5) continue;

    const Eigen::Vector2d line = fitWallLine(wall);
    DoorObservation obs;
    obs.range_m = line[0];
    obs.yaw_rad = -std::atan(line[1]);
    obs.coverage = coverage;
    obs.points = static_cast<int>(wall.size());
    obs.lateral_m = openingCentre(wall, c.half_width_m, 2.0);
    obs.T_robot_door = Eigen::Translation3d(obs.range_m + line[1] * obs.lateral_m, obs.lateral_m, 0.0) *
                       Eigen::AngleAxisd(obs.yaw_rad, Eigen::Vector3d::UnitZ());
    best = obs;
  }
  return best;
}

}  // namespace tslam::app
