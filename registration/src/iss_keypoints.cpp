#include "tslam/registration/iss_keypoints.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <stdexcept>

#include "parallel.hpp"

namespace tslam::registration {

namespace {

// Saliency of point i: the smallest eigenvalue of its neighbourhood
// covariance if the eigenvalue ratios pass, else 0 (not a candidate).
float saliency(const KdTree& tree, std::size_t i, const IssConfig& config, std::vector<KdTree::Neighbour>& neighbours) {
  const auto& points = tree.points();
  tree.radius(points[i], static_cast<float>(config.salient_radius_m), neighbours);
  if (neighbours.size() < static_cast<std::size_t>(std::max(config.min_neighbours, 3))) return 0.0f;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& nb : neighbours) mean += points[nb.index].cast<double>();
  mean /= static_cast<double>(neighbours.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& nb : neighbours) {
    const Eigen::Vector3d d = points[nb.index].cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov / static_cast<double>(neighbours.size()), Eigen::EigenvaluesOnly);
  const double l2 = eig.eigenvalues()[0], l1 = eig.eigenvalues()[1], l0 = eig.eigenvalues()[2];
  if (!(l2 > 0.0) || l1 / l0 >= config.gamma_21 || l2 / l1 >= config.gamma_32 || l2 / l0 < config.min_l2_ratio)
    return 0.0f;
  return static_cast<float>(l2);
}

// True if no candidate within the NMS radius is more salient (ties go to
// the lower index, so exactly one of two equal neighbours survives).
bool isLocalMaximum(const KdTree& tree, std::size_t i, const std::vector<float>& saliencies, float radius,
                    std::vector<KdTree::Neighbour>& neighbours) {
  tree.radius(tree.points()[i], radius, neighbours);
  for (const auto& nb : neighbours) {
    const float s = saliencies[nb.index];
    if (s > saliencies[i] || (s == saliencies[i] && nb.index < i)) return false;
  }
  return true;
}

}  // namespace

std::vector<std::size_t> detectIssKeypoints(const PreparedCloud& cloud, const IssConfig& config) {
  if (!(config.salient_radius_m > 0.0) || !(config.non_max_radius_m > 0.0))
    throw std::invalid_argument("ISS: salient_radius_m and non_max_radius_m must be positive");
  const KdTree& tree = cloud.tree();
  const std::size_t n = cloud.size();
  std::vector<float> saliencies(n, 0.0f);
  detail::forEachChunk(n, config.threads, [&](std::size_t, std::size_t begin, std::size_t end) {
    std::vector<KdTree::Neighbour> neighbours;
    for (std::size_t i = begin; i < end; ++i) saliencies[i] = saliency(tree, i, config, neighbours);
  });
  std::vector<char> keep(n, 0);
  const auto nms_radius = static_cast<float>(config.non_max_radius_m);
  detail::forEachChunk(n, config.threads, [&](std::size_t, std::size_t begin, std::size_t end) {
    std::vector<KdTree::Neighbour> neighbours;
    for (std::size_t i = begin; i < end; ++i)
      keep[i] = saliencies[i] > 0.0f && isLocalMaximum(tree, i, saliencies, nms_radius, neighbours);
  });
  std::vector<std::size_t> keypoints;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) keypoints.push_back(i);
  if (config.max_keypoints > 0 && keypoints.size() > config.max_keypoints) {
    std::stable_sort(keypoints.begin(), keypoints.end(),
                     [&](std::size_t a, std::size_t b) { return saliencies[a] > saliencies[b]; });
    keypoints.resize(config.max_keypoints);
    std::sort(keypoints.begin(), keypoints.end());
  }
  return keypoints;
}

}  // namespace tslam::registration
