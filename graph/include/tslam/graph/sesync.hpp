#pragma once
// SE-Sync's isotropic edge weights and objective (Rosen et al., IJRR 2019),
// for comparing our optimum with the published global optima F*:
//   F = sum kappa ||R_j - R_i R_ij||_F^2 + tau ||t_j - t_i - R_i t_ij||^2
// 2D: tau = 2 / tr(Sigma_t), kappa = I_thth; 3D: tau = 3 / tr(Sigma_t),
// kappa = 3 / (2 tr(Sigma_R)), Sigma = inverse of each diagonal information block.
#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct SesyncWeights {
  double tau = 0.0;
  double kappa = 0.0;
};

SesyncWeights sesyncWeights(const Edge& edge, Dimension dimension);

// The g2o information matrix whose chi2 equals SE-Sync's cost term: for
// SE(3) exactly (||R_E - I||_F^2 = 8 |vec q_E|^2), diag(tau I, 8 kappa I);
// for SE(2), diag(tau, tau, 2 kappa) (exact to second order in the angle).
Matrix6d sesyncInformation(const SesyncWeights& w, Dimension dimension);

// Replaces every edge's information matrix by its SE-Sync isotropic one.
void applySesyncWeights(PoseGraph& graph);

// F at the graph's current estimate, with weights from `weights_source`'s
// information matrices (the original file's), edge for edge.
double sesyncObjective(const PoseGraph& graph, const PoseGraph& weights_source);

}  // namespace tslam::graph
