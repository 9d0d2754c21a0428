#include "tslam/app/survey_map.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "tslam/app/export/reconstruction.hpp"
#include "tslam/registration/kdtree.hpp"

namespace tslam::app {

namespace {

// Fewer neighbours give a covariance too noisy to compare.
constexpr std::size_t kMinNeighbours = 5;  // a 2D laser's wall at 0.1 m voxels: 7 within 0.3 m
// A map whose heights all lie within this is a 2D laser's.
constexpr float kPlanarExtent_m = 1e-3f;

bool isPlanar(const std::vector<Eigen::Vector3f>& points) {
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  for (const Eigen::Vector3f& p : points) {
    lo = std::min(lo, p.z());
    hi = std::max(hi, p.z());
  }
  return hi - lo < kPlanarExtent_m;
}

// 0.5 ln det(2 pi e Sigma) of the neighbours' covariance (in the plane when
// planar); NaN for a degenerate neighbourhood.
double entropyOf(const std::vector<Eigen::Vector3f>& points, const std::vector<registration::KdTree::Neighbour>& near,
                 bool planar) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& n : near) mean += points[n.index].cast<double>();
  mean /= static_cast<double>(near.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& n : near) {
    const Eigen::Vector3d d = points[n.index].cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(near.size());
  const double two_pi_e = 2.0 * std::numbers::pi * std::numbers::e;
  const double det = planar ? (two_pi_e * two_pi_e) * cov.topLeftCorner<2, 2>().determinant()
                            : (two_pi_e * two_pi_e * two_pi_e) * cov.determinant();
  return det > 0.0 ? 0.5 * std::log(det) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::vector<Eigen::Vector3f> surveyMap(const Pipeline& pipeline, double voxel_m) {
  std::vector<std::filesystem::path> files;
  eval::Trajectory trajectory;
  if (pipeline.store().folder().empty()) return {};
  for (const KeyframeRecord& kf : pipeline.keyframes()) {
    const std::filesystem::path file = pipeline.store().pathOf(kf.id);
    if (!std::filesystem::exists(file)) continue;
    files.push_back(file);
    trajectory.push_back({kf.stamp, pipeline.graph().estimate(kf.id)});
  }
  if (files.empty()) return {};
  exports::ReconstructionOptions options;
  options.voxel_m = voxel_m;
  return exports::mergeKeyframeClouds(files, trajectory, options).cloud.positions;
}

MapConsistency mapConsistency(const std::vector<Eigen::Vector3f>& map_world, double radius_m, std::size_t max_points) {
  MapConsistency result;
  result.radius_m = radius_m;
  result.mean_entropy = std::numeric_limits<double>::quiet_NaN();
  if (map_world.empty()) return result;
  result.planar = isPlanar(map_world);
  const registration::KdTree tree(map_world);
  const std::size_t stride = std::max<std::size_t>(1, map_world.size() / std::max<std::size_t>(1, max_points));
  std::vector<registration::KdTree::Neighbour> near;
  double sum = 0.0;
  for (std::size_t i = 0; i < map_world.size(); i += stride) {
    if (tree.radius(map_world[i], static_cast<float>(radius_m), near) < kMinNeighbours) continue;
    const double h = entropyOf(tree.points(), near, result.planar);
    if (!std::isfinite(h)) continue;
    sum += h;
    ++result.points_scored;
  }
  if (result.points_scored > 0) result.mean_entropy = sum / static_cast<double>(result.points_scored);
  return result;
}

}  // namespace tslam::app
