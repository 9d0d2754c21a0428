// Chordal relaxation and spanning-tree composition.
#include <catch2/catch.hpp>

#include "graph_test_util.hpp"
#include "tslam/graph/initialisation.hpp"

using namespace tslam::graph;

TEST_CASE("chordal initialisation recovers exact poses from noise-free edges and a random start") {
  for (Dimension dim : {Dimension::kSE3, Dimension::kSE2}) {
    std::mt19937 rng(9);
    test::RingGraph ring = test::ringGraph(40, dim, rng);
    ring.graph.setFixed(0, true);
    for (int k = 1; k < 40; ++k)
      ring.graph.setEstimate(k, dim == Dimension::kSE2 ? test::planarPose(k, -k, 0.3 * k) : test::randomPose(rng, 20));
    chordalInitialise(ring.graph);
    CHECK(test::maxTranslationError(ring.graph, ring.truth) < 1e-9);
    CHECK(ring.graph.chi2() < 1e-15);
  }
}

TEST_CASE("chordal initialisation lands close to the optimum on a noisy graph") {
  std::mt19937 rng(10);
  test::RingGraph ring = test::ringGraph(100, Dimension::kSE3, rng, 0.02, 0.01);
  PoseGraph optimum = ring.graph;
  optimum.optimize();
  for (int k = 1; k < 100; ++k) ring.graph.setEstimate(k, test::randomPose(rng, 10));
  const double random_chi2 = ring.graph.chi2();
  chordalInitialise(ring.graph);
  CHECK(ring.graph.chi2() < 1e-4 * random_chi2);
  CHECK(test::maxTranslationError(ring.graph, ring.truth) < 1.0);  // ring radius 10 m, start sigma 10 m
  ring.graph.optimize();
  CHECK(ring.graph.chi2() == Approx(optimum.chi2()).epsilon(1e-5));
}

TEST_CASE("spanning tree composition keeps known vertices and follows odometry") {
  std::mt19937 rng(12);
  test::RingGraph ring = test::ringGraph(30, Dimension::kSE3, rng);
  std::vector<bool> known(30, false);
  known[0] = true;
  for (int k = 1; k < 30; ++k) ring.graph.setEstimate(k, Eigen::Isometry3d::Identity());
  const SpanningTreeReport r = composeSpanningTree(ring.graph, known);
  CHECK(r.composed == 29);
  CHECK(r.roots == 0);
  CHECK(test::maxTranslationError(ring.graph, ring.truth) < 1e-9);

  PoseGraph two;  // two components, nothing known: each rooted at identity
  for (int k = 0; k < 4; ++k) two.addVertex(k, test::randomPose(rng));
  Edge e;
  e.from = 0, e.to = 1, e.T_from_to = test::randomPose(rng);
  two.addEdge(e);
  e.from = 2, e.to = 3;
  two.addEdge(e);
  const SpanningTreeReport r2 = composeSpanningTree(two);
  CHECK(r2.roots == 2);
  CHECK(r2.composed == 2);
  CHECK(two.estimate(2).isApprox(Eigen::Isometry3d::Identity()));
  CHECK(two.estimate(3).isApprox(e.T_from_to, 1e-12));
}

TEST_CASE("the best-start solve keeps the lower minimum of the chordal and the given start") {
  std::mt19937 rng(14);
  test::RingGraph ring = test::ringGraph(60, Dimension::kSE3, rng, 0.02, 0.01);
  ring.graph.setFixed(0, true);
  PoseGraph optimum = ring.graph;
  optimum.optimize();

  SECTION("a far given start: the chordal start alone (the given one costs more than its minimum)") {
    PoseGraph g = ring.graph;
    for (int k = 1; k < 60; ++k) g.setEstimate(k, test::randomPose(rng, 10));
    PoseGraph given_only = g;
    given_only.optimize();
    const BestStartSummary s = optimizeFromBestStart(g);
    CHECK(s.start == "chordal");
    CHECK(s.solves == 1);
    CHECK(s.given_initial_cost > s.chordal_cost);
    CHECK(g.chi2() == Approx(s.summary.chi2_final));
    CHECK(g.chi2() <= given_only.chi2() * (1.0 + 1e-9));
    CHECK(g.chi2() == Approx(optimum.chi2()).epsilon(1e-5));
  }
  SECTION("a given start below what the chordal start reaches is solved too and kept") {
    LmOptions one_step;
    one_step.max_iterations = 1;  // the chordal run stops above the optimum
    PoseGraph g = optimum;
    const BestStartSummary s = optimizeFromBestStart(g, one_step);
    CHECK(s.solves == 2);
    CHECK(s.start == "given");
    CHECK(s.given_initial_cost < s.chordal_cost);
    CHECK(g.chi2() <= optimum.chi2() * (1.0 + 1e-12));
  }
}
