#pragma once
// Helpers shared by the graph tests: random poses and small synthetic graphs.
#include <random>

#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph::test {

inline Eigen::Isometry3d randomPose(std::mt19937& rng, double translation_scale = 2.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << translation_scale * n(rng), translation_scale * n(rng), translation_scale * n(rng);
  T.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  return T;
}

inline Eigen::Isometry3d planarPose(double x, double y, double theta) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << x, y, 0.0;
  T.linear() = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// Small perturbation: translation sigma_t (m), rotation sigma_r (rad).
inline Eigen::Isometry3d perturbation(std::mt19937& rng, double sigma_t, double sigma_r, bool planar = false) {
  std::normal_distribution<double> n(0.0, 1.0);
  if (planar) return planarPose(sigma_t * n(rng), sigma_t * n(rng), sigma_r * n(rng));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << sigma_t * n(rng), sigma_t * n(rng), sigma_t * n(rng);
  const Eigen::Vector3d w(sigma_r * n(rng), sigma_r * n(rng), sigma_r * n(rng));
  if (w.norm() > 0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  return T;
}

// A ring of `n` poses (a tunnel loop of the given radius) with odometry
// edges, a closing edge and a few chords; measurements exact unless noisy.
struct RingGraph {
  PoseGraph graph;
  std::vector<Eigen::Isometry3d> truth;
};

inline RingGraph ringGraph(int n, Dimension dim, std::mt19937& rng, double noise_t = 0.0, double noise_r = 0.0) {
  RingGraph out{PoseGraph(dim), {}};
  const bool planar = dim == Dimension::kSE2;
  const double radius = 10.0;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * 3.14159265358979 * k / n;
    Eigen::Isometry3d T = planarPose(radius * std::cos(a), radius * std::sin(a), a + 1.5707963267949);
    if (!planar) T.translation().z() = 0.5 * std::sin(3 * a);
    out.truth.push_back(T);
  }
  auto add = [&](int i, int j, EdgeKind kind) {
    Edge e;
    e.from = i, e.to = j, e.kind = kind;
    e.T_from_to = out.truth[i].inverse() * out.truth[j] * perturbation(rng, noise_t, noise_r, planar);
    e.information = Matrix6d::Identity() * 100.0;
    out.graph.addEdge(e);
  };
  for (int k = 0; k < n; ++k) out.graph.addVertex(k, out.truth[k]);
  for (int k = 0; k + 1 < n; ++k) add(k, k + 1, EdgeKind::kOdometry);
  add(n - 1, 0, EdgeKind::kLoopClosure);
  for (int k = 0; k + n / 2 < n; k += std::max(1, n / 6)) add(k, k + n / 2, EdgeKind::kLoopClosure);
  return out;
}

inline double maxTranslationError(const PoseGraph& g, const std::vector<Eigen::Isometry3d>& truth) {
  double worst = 0.0;
  for (std::size_t k = 0; k < truth.size(); ++k)
    worst = std::max(worst, (g.estimate(static_cast<VertexId>(k)).translation() - truth[k].translation()).norm());
  return worst;
}

}  // namespace tslam::graph::test
