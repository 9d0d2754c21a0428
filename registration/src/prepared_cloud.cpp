#include "tslam/registration/prepared_cloud.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>

#include "parallel.hpp"

namespace tslam::registration {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

struct LocalPlane {
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  float planarity = 0.0f;
};

// PCA of the neighbourhood: the normal is the eigenvector of the smallest
// covariance eigenvalue; planarity (l1 - l2) / l0 with l0 >= l1 >= l2.
LocalPlane fitPlane(const std::vector<Eigen::Vector3f>& points, const std::vector<KdTree::Neighbour>& neighbours) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& nb : neighbours) mean += points[nb.index].cast<double>();
  mean /= static_cast<double>(neighbours.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& nb : neighbours) {
    const Eigen::Vector3d d = points[nb.index].cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  const Eigen::Vector3d l = eig.eigenvalues();  // ascending
  LocalPlane plane;
  if (!(l[2] > 0.0)) return plane;
  plane.normal = eig.eigenvectors().col(0).cast<float>().normalized();
  plane.planarity = static_cast<float>((l[1] - l[0]) / l[2]);
  return plane;
}

// planar: PCA of the neighbours' x-y only; the normal across their line, in the plane.
LocalPlane fitLineInPlane(const std::vector<Eigen::Vector3f>& points,
                          const std::vector<KdTree::Neighbour>& neighbours) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& nb : neighbours) mean += points[nb.index].head<2>().cast<double>();
  mean /= static_cast<double>(neighbours.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& nb : neighbours) {
    const Eigen::Vector2d d = points[nb.index].head<2>().cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;
  eig.computeDirect(cov);
  const Eigen::Vector2d l = eig.eigenvalues();  // ascending
  LocalPlane plane;
  if (!(l[1] > 0.0)) return plane;
  const Eigen::Vector2d n = eig.eigenvectors().col(0).normalized();
  plane.normal = Eigen::Vector3f(static_cast<float>(n.x()), static_cast<float>(n.y()), 0.0f);
  plane.planarity = static_cast<float>((l[1] - l[0]) / l[1]);
  return plane;
}

void findNeighbours(const KdTree& tree, const Eigen::Vector3f& query, const NormalConfig& config,
                    std::vector<KdTree::Neighbour>& out) {
  const auto k = static_cast<std::size_t>(std::max(config.k_neighbours, 1));
  if (config.radius_m > 0.0) {
    tree.radius(query, static_cast<float>(config.radius_m), out);
    if (out.size() > k) out.resize(k);
  } else {
    tree.knn(query, k, out);
  }
}

void estimateNormals(const KdTree& tree, const NormalConfig& config, std::vector<Eigen::Vector3f>& normals,
                     std::vector<float>& planarity) {
  const auto& points = tree.points();
  normals.assign(points.size(), Eigen::Vector3f::Zero());
  planarity.assign(points.size(), 0.0f);
  const auto min_neighbours = static_cast<std::size_t>(std::max(config.min_neighbours, 3));
  detail::forEachChunk(points.size(), config.threads, [&](std::size_t, std::size_t begin, std::size_t end) {
    std::vector<KdTree::Neighbour> neighbours;
    for (std::size_t i = begin; i < end; ++i) {
      findNeighbours(tree, points[i], config, neighbours);
      if (neighbours.size() < min_neighbours) continue;
      LocalPlane plane = config.planar ? fitLineInPlane(points, neighbours) : fitPlane(points, neighbours);
      if (plane.normal.dot(config.viewpoint - points[i]) < 0.0f) plane.normal = -plane.normal;
      normals[i] = plane.normal;
      planarity[i] = plane.planarity;
    }
  });
}

}  // namespace

PreparedCloud PreparedCloud::build(PointCloud sampled, const NormalConfig& normals) {
  PreparedCloud out;
  auto start = Clock::now();
  out.tree_ = std::make_unique<KdTree>(sampled.positions);
  out.timing_.tree_ms = msSince(start);
  start = Clock::now();
  estimateNormals(*out.tree_, normals, sampled.normals, out.planarity_);
  out.timing_.normals_ms = msSince(start);
  out.cloud_ = std::move(sampled);
  return out;
}

PreparedCloud PreparedCloud::build(const PointCloud& raw, const SamplingConfig& sampling, const NormalConfig& normals) {
  const auto start = Clock::now();
  PointCloud sampled = sampleCloud(raw, sampling);
  const double sampling_ms = msSince(start);
  PreparedCloud out = build(std::move(sampled), normals);
  out.timing_.sampling_ms = sampling_ms;
  return out;
}

}  // namespace tslam::registration
