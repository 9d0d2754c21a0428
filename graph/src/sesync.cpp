#include "tslam/graph/sesync.hpp"

#include <stdexcept>

#include "tslam/graph/residuals.hpp"

namespace tslam::graph {

SesyncWeights sesyncWeights(const Edge& edge, Dimension dimension) {
  const Matrix6d& I = edge.information;
  if (dimension == Dimension::kSE2) return {2.0 / I.topLeftCorner<2, 2>().inverse().trace(), I(2, 2)};
  return {3.0 / I.topLeftCorner<3, 3>().inverse().trace(), 3.0 / (2.0 * I.bottomRightCorner<3, 3>().inverse().trace())};
}

Matrix6d sesyncInformation(const SesyncWeights& w, Dimension dimension) {
  Matrix6d info = Matrix6d::Zero();
  if (dimension == Dimension::kSE2) {
    info.diagonal().head<3>() << w.tau, w.tau, 2.0 * w.kappa;
  } else {
    info.diagonal() << w.tau, w.tau, w.tau, 8.0 * w.kappa, 8.0 * w.kappa, 8.0 * w.kappa;
  }
  return info;
}

void applySesyncWeights(PoseGraph& graph) {
  for (std::size_t k = 0; k < graph.edges().size(); ++k) {
    Edge& e = graph.edge(k);
    e.information = sesyncInformation(sesyncWeights(e, graph.dimension()), graph.dimension());
  }
}

double sesyncObjective(const PoseGraph& graph, const PoseGraph& weights_source) {
  if (weights_source.edges().size() != graph.edges().size())
    throw std::invalid_argument("sesyncObjective: the weight source has a different number of edges");
  double F = 0.0;
  for (std::size_t k = 0; k < graph.edges().size(); ++k) {
    const Edge& e = graph.edges()[k];
    const SesyncWeights w = sesyncWeights(weights_source.edges()[k], graph.dimension());
    const Eigen::Isometry3d& Ti = graph.estimate(e.from);
    const Eigen::Isometry3d& Tj = graph.estimate(e.to);
    const Eigen::Matrix3d rotation_residual = Tj.linear() - Ti.linear() * e.T_from_to.linear();
    const Eigen::Vector3d translation_residual =
        Tj.translation() - Ti.translation() - Ti.linear() * e.T_from_to.translation();
    // SE(2) poses are planar, so the 3x3 residuals hold the 2x2 ones plus zeros.
    F += w.kappa * rotation_residual.squaredNorm() + w.tau * translation_residual.squaredNorm();
  }
  return F;
}

}  // namespace tslam::graph
