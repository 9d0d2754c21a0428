#include "tslam/app/edge_consistency.hpp"

#include <Eigen/Eigenvalues>

#include "tslam/graph/residuals.hpp"

namespace tslam::app::eval {

namespace {

const char* kindName(graph::EdgeKind kind) {
  switch (kind) {
    case graph::EdgeKind::kOdometry: return "sms";
    case graph::EdgeKind::kLoopClosure: return "loop";
    case graph::EdgeKind::kOther: break;
  }
  return "neighbour";
}

// Eigenvalues above this fraction of the largest count towards the rank.
int rankOf(const graph::Matrix6d& information) {
  const Eigen::SelfAdjointEigenSolver<graph::Matrix6d> eigen(information, Eigen::EigenvaluesOnly);
  const double largest = eigen.eigenvalues().maxCoeff();
  if (!(largest > 0.0)) return 0;
  int rank = 0;
  for (int k = 0; k < 6; ++k) rank += eigen.eigenvalues()[k] > 1e-9 * largest;
  return rank;
}

}  // namespace

std::map<std::string, EdgeConsistency> edgeConsistency(
    const graph::PoseGraph& graph, const std::function<std::optional<hal::Time>(graph::VertexId)>& stamp_of,
    const std::function<Eigen::Isometry3d(hal::Time)>& T_world_robot_true) {
  std::map<std::string, EdgeConsistency> out;
  for (const graph::Edge& e : graph.edges()) {
    const auto stamp_from = stamp_of(e.from), stamp_to = stamp_of(e.to);
    if (!stamp_from || !stamp_to) continue;
    // The edge's own error convention (g2o's), at the true poses.
    const graph::Vector6d error = graph::se3Error(graph::toSe3(T_world_robot_true(*stamp_from)),
                                                  graph::toSe3(T_world_robot_true(*stamp_to)),
                                                  graph::toSe3(e.T_from_to));
    EdgeConsistency& c = out[kindName(e.kind)];
    ++c.edges;
    c.mean_nees += error.dot(e.information * error);
    c.mean_rank += rankOf(e.information);
  }
  for (auto& [kind, c] : out) {
    c.mean_nees /= static_cast<double>(c.edges);
    c.mean_rank /= static_cast<double>(c.edges);
  }
  return out;
}

}  // namespace tslam::app::eval
