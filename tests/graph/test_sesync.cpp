// SE-Sync's isotropic weights and objective against hand-computed values.
#include <catch2/catch.hpp>
#include <cmath>

#include "tslam/graph/sesync.hpp"

using namespace tslam::graph;

TEST_CASE("SE-Sync weights and objective match the formulas, and the weighted chi2 equals F in 3D") {
  PoseGraph g(Dimension::kSE3);
  const double angle = 0.1;
  g.addVertex(0, Eigen::Isometry3d::Identity(), true);
  Eigen::Isometry3d T_world_1(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
  T_world_1.translation() << 1.0, 0.0, 0.0;
  g.addVertex(1, T_world_1);
  Edge e;
  e.from = 0, e.to = 1;  // measured identity: the whole pose is error
  e.information = Matrix6d::Identity();
  e.information.diagonal() << 4, 4, 4, 9, 9, 9;
  g.addEdge(e);
  const SesyncWeights w = sesyncWeights(g.edges()[0], Dimension::kSE3);
  CHECK(w.tau == Approx(3.0 / 0.75));           // 3 / tr(Sigma_t)
  CHECK(w.kappa == Approx(3.0 / (2.0 / 3.0)));  // 3 / (2 tr(Sigma_R))
  // ||Rz(a) - I||_F^2 = 4 (1 - cos a); ||t||^2 = 1.
  const double F = w.kappa * 4.0 * (1.0 - std::cos(angle)) + w.tau * 1.0;
  CHECK(sesyncObjective(g, g) == Approx(F));
  const PoseGraph original = g;
  applySesyncWeights(g);
  CHECK(g.chi2() == Approx(F));
  CHECK(sesyncObjective(g, original) == Approx(F));  // weights come from the source graph
}

TEST_CASE("SE-Sync weights in 2D: tau from the translation covariance, kappa the angle information") {
  PoseGraph g(Dimension::kSE2);
  g.addVertex(0, Eigen::Isometry3d::Identity(), true);
  g.addVertex(1, Eigen::Isometry3d(Eigen::Translation3d(0.0, 2.0, 0.0)));
  Edge e;
  e.from = 0, e.to = 1;
  e.information = Matrix6d::Identity();
  e.information.topLeftCorner<3, 3>().diagonal() << 10, 40, 25;
  g.addEdge(e);
  const SesyncWeights w = sesyncWeights(g.edges()[0], Dimension::kSE2);
  CHECK(w.tau == Approx(2.0 / (0.1 + 0.025)));
  CHECK(w.kappa == Approx(25.0));
  CHECK(sesyncObjective(g, g) == Approx(w.tau * 4.0));
  CHECK_THROWS_AS(sesyncObjective(g, PoseGraph(Dimension::kSE2)), std::invalid_argument);
}
