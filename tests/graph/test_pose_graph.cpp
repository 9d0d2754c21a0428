// The solver: known optima, fixed vertices and priors, incremental == batch,
// robust kernels, gauge handling and marginal covariances.
#include <catch2/catch.hpp>

#include "graph_test_util.hpp"
#include "tslam/graph/pose_graph.hpp"

using namespace tslam::graph;
using test::planarPose;

namespace {

Edge edgeBetween(VertexId i, VertexId j, const Eigen::Isometry3d& Z, double info = 1.0) {
  Edge e;
  e.from = i, e.to = j, e.T_from_to = Z;
  e.information = Matrix6d::Identity() * info;
  return e;
}

Eigen::Isometry3d translation(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << x, y, z;
  return T;
}

}  // namespace

TEST_CASE("consistent ring graph: LM recovers the true poses from a perturbed start (SE3 and SE2)") {
  for (Dimension dim : {Dimension::kSE3, Dimension::kSE2}) {
    std::mt19937 rng(5);
    test::RingGraph ring = test::ringGraph(60, dim, rng);
    ring.graph.setFixed(0, true);
    for (int k = 1; k < 60; ++k)
      ring.graph.setEstimate(k, ring.truth[k] * test::perturbation(rng, 0.3, 0.1, dim == Dimension::kSE2));
    const OptimizeSummary s = ring.graph.optimize();
    INFO((dim == Dimension::kSE2 ? "SE2" : "SE3") << " termination " << terminationName(s.termination));
    CHECK(s.chi2_initial > 1.0);
    CHECK(s.chi2_final < 1e-12);
    CHECK(test::maxTranslationError(ring.graph, ring.truth) < 1e-6);
    CHECK(s.chi2_final == Approx(ring.graph.chi2()).margin(1e-15));
  }
}

TEST_CASE("two conflicting measurements of one vertex: the optimum is their information-weighted mean") {
  PoseGraph g;
  g.addVertex(0, Eigen::Isometry3d::Identity(), true);
  g.addVertex(1, translation(5, 5, 5));
  g.addEdge(edgeBetween(0, 1, translation(1, 0, 0), 3.0));
  g.addEdge(edgeBetween(0, 1, translation(2, 0, 0), 1.0));
  const OptimizeSummary s = g.optimize();
  CHECK(g.estimate(1).translation().x() == Approx(1.25).epsilon(1e-9));
  CHECK(g.estimate(1).translation().tail<2>().norm() < 1e-9);
  // chi2 at the mean: 3 * 0.25^2 + 1 * 0.75^2 = 0.75
  CHECK(s.chi2_final == Approx(0.75).epsilon(1e-9));
  CHECK(s.termination != Termination::kMaxIterations);
}

TEST_CASE("a fixed vertex does not move and a prior holds its vertex against the edges") {
  PoseGraph g;
  const Eigen::Isometry3d door = translation(10, 2, 0);
  g.addVertex(0, Eigen::Isometry3d::Identity(), true);
  g.addVertex(1, translation(4, 0, 0));
  g.addVertex(2, door, true);
  g.addEdge(edgeBetween(0, 1, translation(5, 0, 0)));
  g.addEdge(edgeBetween(1, 2, translation(5, 0, 0)));  // disagrees with the fixed door by 2 m in y
  g.optimize();
  CHECK(g.estimate(0).isApprox(Eigen::Isometry3d::Identity(), 1e-15));
  CHECK(g.estimate(2).isApprox(door, 1e-15));

  PoseGraph h;
  h.addVertex(0, Eigen::Isometry3d::Identity());
  h.addVertex(1, translation(3, 0, 0));
  h.addEdge(edgeBetween(0, 1, translation(5, 0, 0), 1.0));
  Prior start, station;
  start.vertex = 0, start.information = Matrix6d::Identity() * 1e8;
  station.vertex = 1, station.T_world_vertex = translation(6, 0, 0), station.information = Matrix6d::Identity() * 1e8;
  h.addPrior(start);
  h.addPrior(station);
  const OptimizeSummary s = h.optimize();
  CHECK(s.gauge_fixed.empty());  // priors anchor the gauge
  CHECK((h.estimate(1).translation() - Eigen::Vector3d(6, 0, 0)).norm() < 1e-6);
  CHECK(h.estimate(0).translation().norm() < 1e-6);
}

TEST_CASE("without fixed vertex or prior, the first vertex of each component holds the gauge") {
  PoseGraph g;
  for (int k = 0; k < 4; ++k) g.addVertex(k, translation(k, 0, 0));
  g.addEdge(edgeBetween(0, 1, translation(2, 0, 0)));
  g.addEdge(edgeBetween(2, 3, translation(2, 0, 0)));
  const OptimizeSummary s = g.optimize();
  CHECK(s.gauge_fixed == std::vector<VertexId>{0, 2});
  CHECK(g.estimate(0).translation().x() == 0.0);
  CHECK(g.estimate(1).translation().x() == Approx(2.0));
  CHECK(g.estimate(3).translation().x() == Approx(4.0));
}

TEST_CASE("incremental add and reoptimise equals the batch solution") {
  std::mt19937 rng(21);
  const test::RingGraph ring = test::ringGraph(80, Dimension::kSE3, rng, 0.05, 0.02);
  PoseGraph incremental;
  LmOptions few;
  few.max_iterations = 5;
  int reused_ordering = 0;
  incremental.addVertex(0, ring.truth[0], true);
  for (int k = 1; k < 80; ++k) {
    // Dead-reckoned estimate of the new vertex, then its edges to earlier vertices.
    const Edge& odo = ring.graph.edges()[k - 1];
    incremental.addVertex(k, incremental.estimate(k - 1) * odo.T_from_to);
    for (const Edge& e : ring.graph.edges())
      if (std::max(e.from, e.to) == k) incremental.addEdge(e);
    reused_ordering += incremental.optimize(few).reused_ordering ? 1 : 0;
  }
  LmOptions tight;
  tight.function_tolerance = 1e-12;
  incremental.optimize(tight);
  PoseGraph batch = ring.graph;
  batch.setFixed(0, true);
  batch.optimize(tight);
  CHECK(reused_ordering > 40);
  CHECK(incremental.chi2() == Approx(batch.chi2()).epsilon(1e-8));
  for (int k = 0; k < 80; ++k)
    CHECK((incremental.estimate(k).translation() - batch.estimate(k).translation()).norm() < 1e-6);
}

TEST_CASE("a stiff arm rotated about a weak joint comes back in a few LM iterations") {
  // The flat valley of real graphs (parking-garage): a rigid part of the graph
  // turning about a pivot costs little. Vertex 0 is fixed; edge 0-1 holds
  // vertex 1's position stiffly and its rotation weakly; the arm 1..20 is
  // stiff. Start: the arm turned by 1 rad about vertex 1. With the group
  // exponential as retraction the turn is a straight line in the tangent
  // space (Newton on the joint angle): 10 iterations; with t + R dt the arm
  // stretches along the tangents (gain stuck near 0.57): not converged after
  // 100. The stiff arm's diagonal makes the initial damping 1e6 times the
  // joint's curvature: with Nielsen's decrease bounded by 1/3, 21.
  PoseGraph g;
  const int n = 21;
  const Eigen::Isometry3d turn =
      translation(1, 0, 0) * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()) * translation(-1, 0, 0);
  g.addVertex(0, Eigen::Isometry3d::Identity(), true);
  for (int k = 1; k < n; ++k) g.addVertex(k, turn * translation(k, 0, 0));
  Edge joint = edgeBetween(0, 1, translation(1, 0, 0), 1e6);
  joint.information.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity();
  g.addEdge(joint);
  for (int k = 1; k + 1 < n; ++k) g.addEdge(edgeBetween(k, k + 1, translation(1, 0, 0), 1e6));
  const OptimizeSummary s = g.optimize();
  INFO("iterations " << s.iterations << ", termination " << terminationName(s.termination));
  CHECK(s.chi2_final < 1e-12);
  CHECK((g.estimate(n - 1).translation() - Eigen::Vector3d(n - 1, 0, 0)).norm() < 1e-6);
  CHECK(s.iterations <= 12);
}

TEST_CASE("a second optimise on an unchanged graph reuses the symbolic analysis") {
  std::mt19937 rng(2);
  test::RingGraph ring = test::ringGraph(30, Dimension::kSE2, rng, 0.05, 0.01);
  CHECK_FALSE(ring.graph.optimize().reused_symbolic);
  CHECK(ring.graph.optimize().reused_symbolic);
  ring.graph.setFixed(3, true);
  CHECK_FALSE(ring.graph.optimize().reused_symbolic);
}

TEST_CASE("a robust kernel keeps a false loop closure from bending the ring but plain least squares bends") {
  std::mt19937 rng(8);
  const test::RingGraph ring = test::ringGraph(60, Dimension::kSE3, rng, 0.01, 0.002);
  auto solve = [&](KernelType kernel) {
    PoseGraph g = ring.graph;
    g.setFixed(0, true);
    Edge wrong = edgeBetween(10, 40, translation(1, 0, 0), 100.0);  // vertices 10 and 40 are ~20 m apart
    wrong.kind = EdgeKind::kLoopClosure;
    g.addEdge(wrong);
    g.setKernel(EdgeKind::kLoopClosure, RobustKernel{kernel, 1.0});
    g.optimize();
    return test::maxTranslationError(g, ring.truth);
  };
  const double plain = solve(KernelType::kNone), dcs = solve(KernelType::kDcs), cauchy = solve(KernelType::kCauchy);
  CHECK(plain > 1.0);
  CHECK(dcs < 0.1);
  CHECK(cauchy < 0.1);
}

TEST_CASE("marginal covariance of a prior alone is its inverse information and along a chain it adds up") {
  PoseGraph g;
  g.addVertex(0, Eigen::Isometry3d::Identity());
  Prior p;
  p.vertex = 0;
  p.information = Matrix6d::Identity();
  p.information.diagonal() << 4, 9, 16, 1, 1, 1;
  g.addPrior(p);
  const Eigen::MatrixXd cov = g.marginalCovariances({0})[0];
  // g2o's rotation error is the quaternion vector, half the tangent angle:
  // in the solver's tangent space the rotation covariance is 4 Omega_r^-1.
  Matrix6d expected = p.information.inverse();
  expected.bottomRightCorner<3, 3>() *= 4.0;
  CHECK((cov - expected).cwiseAbs().maxCoeff() < 1e-12);

  PoseGraph chain(Dimension::kSE2);
  chain.addVertex(0, Eigen::Isometry3d::Identity(), true);
  chain.addVertex(1, planarPose(1, 0, 0));
  chain.addVertex(2, planarPose(2, 0, 0));
  Edge a = edgeBetween(0, 1, planarPose(1, 0, 0), 100.0), b = edgeBetween(1, 2, planarPose(1, 0, 0), 100.0);
  a.information(2, 2) = b.information(2, 2) = 1e12;  // rotation nearly certain: pure translation noise
  chain.addEdge(a);
  chain.addEdge(b);
  const auto pos = chain.positionCovariancesWorld({0, 1, 2});
  CHECK(pos[0].norm() == 0.0);
  CHECK(pos[1](0, 0) == Approx(0.01).epsilon(1e-6));
  CHECK(pos[2](0, 0) == Approx(0.02).epsilon(1e-6));
  CHECK(pos[2](1, 1) == Approx(0.02).epsilon(1e-6));
  CHECK(pos[2](2, 2) == 0.0);
}

TEST_CASE("bad input to the graph is refused with a message naming it") {
  PoseGraph g;
  g.addVertex(0, Eigen::Isometry3d::Identity());
  CHECK_THROWS_WITH(g.addVertex(0, Eigen::Isometry3d::Identity()), Catch::Contains("vertex 0 already exists"));
  CHECK_THROWS_WITH(g.addEdge(edgeBetween(0, 7, Eigen::Isometry3d::Identity())), Catch::Contains("unknown vertex 7"));
  Edge bad = edgeBetween(0, 0, Eigen::Isometry3d::Identity());
  CHECK_THROWS_WITH(g.addEdge(bad), Catch::Contains("itself"));
  g.addVertex(1, Eigen::Isometry3d::Identity());
  Edge negative = edgeBetween(0, 1, Eigen::Isometry3d::Identity());
  negative.information(2, 2) = -1.0;
  CHECK_THROWS_WITH(g.addEdge(negative), Catch::Contains("not positive semi-definite"));
  PoseGraph planar(Dimension::kSE2);
  CHECK_THROWS_WITH(planar.addVertex(0, translation(0, 0, 1)), Catch::Contains("not planar"));
}

TEST_CASE("attitude priors hold a chain's roll and pitch against tilted edges and leave its heading alone") {
  // 40 vertices 1 m apart along x; each edge measures the step with a pitch
  // of +0.05 deg and a yaw of +0.2 deg (a scan matcher's bias), and the IMU
  // says level at every vertex. Without the priors the chain pitches 2 deg.
  constexpr double kDeg = M_PI / 180.0;
  Eigen::Isometry3d step = translation(1, 0, 0);
  step.linear() = (Eigen::AngleAxisd(0.2 * kDeg, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(0.05 * kDeg, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  for (bool with_priors : {false, true}) {
    PoseGraph g;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    g.addVertex(0, T, true);
    for (VertexId i = 1; i < 40; ++i) {
      T = T * step;
      g.addVertex(i, T);
      Edge e = edgeBetween(i - 1, i, step);
      e.information.diagonal() << 1e4, 1e4, 1e4, 4e4, 4e4, 4e4;  // 1 cm, 0.57 deg (g2o half angle)
      g.addEdge(e);
      if (!with_priors) continue;
      AttitudePrior prior;
      prior.vertex = i;
      prior.up_vertex = Eigen::Vector3d::UnitZ();
      prior.information = Eigen::Matrix2d::Identity() / (0.02 * kDeg * 0.02 * kDeg);
      g.addAttitudePrior(prior);
    }
    g.optimize();
    double max_tilt_deg = 0.0;
    for (VertexId i = 0; i < 40; ++i) {
      const Eigen::Vector3d up = g.estimate(i).linear().transpose() * Eigen::Vector3d::UnitZ();
      max_tilt_deg = std::max(max_tilt_deg, std::acos(std::min(1.0, up.z())) / kDeg);
    }
    const Eigen::Matrix3d R_last = g.estimate(39).linear();
    const double yaw_last_deg = std::atan2(R_last(1, 0), R_last(0, 0)) / kDeg;
    INFO("priors " << with_priors << ": max tilt " << max_tilt_deg << " deg, last yaw " << yaw_last_deg << " deg");
    if (with_priors) {
      CHECK(max_tilt_deg < 0.05);
      CHECK(yaw_last_deg == Approx(39 * 0.2).margin(0.01));  // the heading is the edges' alone
      CHECK(g.chi2() > 0.0);
    } else {
      CHECK(max_tilt_deg > 1.5);
    }
  }
}

TEST_CASE("bad attitude priors are refused with a message naming them") {
  PoseGraph g;
  g.addVertex(0, Eigen::Isometry3d::Identity());
  AttitudePrior prior;
  prior.vertex = 3;
  CHECK_THROWS_WITH(g.addAttitudePrior(prior), Catch::Contains("attitude prior on vertex 3: unknown vertex"));
  prior.vertex = 0;
  prior.up_vertex = Eigen::Vector3d(0, 0, 2);
  CHECK_THROWS_WITH(g.addAttitudePrior(prior), Catch::Contains("not a unit vector"));
  prior.up_vertex = Eigen::Vector3d::UnitZ();
  prior.information(1, 1) = -1.0;
  CHECK_THROWS_WITH(g.addAttitudePrior(prior), Catch::Contains("not positive semi-definite"));
  PoseGraph planar(Dimension::kSE2);
  planar.addVertex(0, Eigen::Isometry3d::Identity());
  prior.information = Eigen::Matrix2d::Identity();
  CHECK_THROWS_WITH(planar.addAttitudePrior(prior), Catch::Contains("no roll or pitch"));
}
