// False loop closures must not bend the map: a planar world driven three
// times around a block, true closures at every revisit, then 10 % false ones
// at wrong places (a corridor mistaken for another). Pairwise consistency
// switches the false ones off, DCS takes what slips through, and the map
// stays where the true closures alone put it.
#include <catch2/catch.hpp>
#include <random>

#include "graph_test_util.hpp"
#include "tslam/graph/loop_consistency.hpp"

using namespace tslam::graph;
using tslam::graph::test::perturbation;
using tslam::graph::test::planarPose;

namespace {

// 1 m steps around a 20 x 10 m rectangle, `laps` times: 60 poses a lap.
std::vector<Eigen::Isometry3d> rectangleLaps(int laps) {
  std::vector<Eigen::Isometry3d> truth;
  const double pi = 3.14159265358979;
  for (int lap = 0; lap < laps; ++lap)
    for (int side = 0; side < 4; ++side) {
      const int length = side % 2 == 0 ? 20 : 10;
      const double heading = side * pi / 2;
      Eigen::Vector2d start = side == 0 ? Eigen::Vector2d(0, 0)
                              : side == 1 ? Eigen::Vector2d(20, 0)
                              : side == 2 ? Eigen::Vector2d(20, 10)
                                          : Eigen::Vector2d(0, 10);
      for (int k = 0; k < length; ++k) {
        const Eigen::Vector2d p = start + k * Eigen::Vector2d(std::cos(heading), std::sin(heading));
        truth.push_back(planarPose(p.x(), p.y(), heading));
      }
    }
  return truth;
}

Matrix6d information(double sigma_m, double sigma_rad) {
  Matrix6d info = Matrix6d::Zero();
  info.diagonal() << Eigen::Vector3d::Constant(1 / (sigma_m * sigma_m)),
      Eigen::Vector3d::Constant(4 / (sigma_rad * sigma_rad));  // g2o: quaternion vector = half angle
  return info;
}

struct World {
  PoseGraph graph;
  std::vector<Eigen::Isometry3d> truth;
  std::vector<Edge> true_closures, false_closures;
};

// Odometry 1 cm / 0.1 deg per 1 m step (the estimates start on it, drifting);
// a true closure every 3rd pose of laps 2 and 3 to the same place a lap
// earlier (2 cm / 0.3 deg); false closures between places 3 m or more apart,
// measured as if they were the same place.
World loopWorld(std::mt19937& rng, double false_fraction) {
  World w;
  w.truth = rectangleLaps(3);
  const int n = static_cast<int>(w.truth.size()), lap = 60;
  Eigen::Isometry3d T_world_estimate = w.truth[0];
  w.graph.addVertex(0, T_world_estimate, true);
  for (int k = 1; k < n; ++k) {
    Edge e;
    e.from = k - 1, e.to = k, e.kind = EdgeKind::kOdometry;
    e.T_from_to = w.truth[k - 1].inverse() * w.truth[k] * perturbation(rng, 0.01, 0.1 * 3.14159 / 180, true);
    e.information = information(0.01, 0.1 * 3.14159 / 180);
    T_world_estimate = T_world_estimate * e.T_from_to;
    w.graph.addVertex(k, T_world_estimate);
    w.graph.addEdge(e);
  }
  auto closure = [&](int from, int to, const Eigen::Isometry3d& T_from_to) {
    Edge e;
    e.from = from, e.to = to, e.kind = EdgeKind::kLoopClosure;
    e.T_from_to = T_from_to * perturbation(rng, 0.02, 0.3 * 3.14159 / 180, true);
    e.information = information(0.02, 0.3 * 3.14159 / 180);
    e.kernel = RobustKernel{KernelType::kDcs, 1.0};
    return e;
  };
  for (int k = lap; k < n; k += 3) w.true_closures.push_back(closure(k - lap, k, w.truth[k - lap].inverse() * w.truth[k]));
  std::uniform_int_distribution<int> any(0, n - 1);
  const auto wanted = static_cast<std::size_t>(false_fraction * static_cast<double>(w.true_closures.size()) + 0.5);
  while (w.false_closures.size() < wanted) {
    int a = any(rng), b = any(rng);
    if (a > b) std::swap(a, b);
    if (b - a < 10 || (w.truth[a].translation() - w.truth[b].translation()).norm() < 3.0) continue;
    // "The same place": no offset, the heading the two poses had.
    Eigen::Isometry3d same_place = Eigen::Isometry3d::Identity();
    same_place.linear() = w.truth[a].linear().transpose() * w.truth[b].linear();
    w.false_closures.push_back(closure(a, b, same_place));
  }
  return w;
}

double maxOffset(const PoseGraph& a, const PoseGraph& b) {
  double worst = 0.0;
  for (const auto& v : a.vertices())
    worst = std::max(worst, (v.T_world_vertex.translation() - b.estimate(v.id).translation()).norm());
  return worst;
}

}  // namespace

TEST_CASE("10 % false loop closures at wrong places leave the map within 5 cm of the true closures' map") {
  // The map from the true closures alone is solved by the same back end
  // (consistency check, graduated DCS); least squares on all closures shows
  // what the false ones would do.
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    World w = loopWorld(rng, 0.10);
    REQUIRE(w.false_closures.size() >= 3);

    PoseGraph reference = w.graph;  // least squares on the true closures alone
    for (const Edge& e : w.true_closures) reference.addEdge(e);
    reference.setKernel(EdgeKind::kLoopClosure, RobustKernel{});
    reference.optimize();
    CHECK(reference.chi2() < 3.0 * 6.0 * static_cast<double>(reference.edges().size()));
    CHECK(test::maxTranslationError(reference, w.truth) < 0.2);

    PoseGraph all = w.graph;
    for (const Edge& e : w.true_closures) all.addEdge(e);
    for (const Edge& e : w.false_closures) all.addEdge(e);
    PoseGraph plain = all;  // least squares believes every closure
    plain.setKernel(EdgeKind::kLoopClosure, RobustKernel{});
    plain.optimize();
    CHECK(maxOffset(plain, reference) > 0.5);

    const ConsistencyResult refused = switchOffInconsistentLoopClosures(all, ConsistencyConfig{});
    std::size_t false_refused = 0, true_refused = 0;
    for (const std::size_t index : refused.rejected) {
      const bool is_false = index >= w.graph.edges().size() + w.true_closures.size();
      false_refused += is_false;
      true_refused += !is_false;
    }
    INFO("refused " << false_refused << " of " << w.false_closures.size() << " false, " << true_refused << " of "
                    << w.true_closures.size() << " true; " << refused.pairs_inconsistent << " of "
                    << refused.pairs_compared << " pairs disagree");
    CHECK(false_refused * 10 >= w.false_closures.size() * 8);
    CHECK(true_refused * 10 <= w.true_closures.size());
    optimizeGraduated(all, LmOptions{});
    // The same back end on the true closures alone: what the false ones changed.
    PoseGraph robust_reference = w.graph;
    for (const Edge& e : w.true_closures) robust_reference.addEdge(e);
    CHECK(switchOffInconsistentLoopClosures(robust_reference, ConsistencyConfig{}).rejected.empty());
    optimizeGraduated(robust_reference, LmOptions{});
    CHECK(maxOffset(all, robust_reference) < 0.05);
    // DCS at Phi 1 weighs the true closures a little unlike least squares.
    CHECK(maxOffset(all, reference) < 0.1);
    UNSCOPED_INFO("seed " << seed << ": map " << maxOffset(all, robust_reference)
                          << " m from the true closures' map (least squares on them: " << maxOffset(all, reference)
                          << " m), " << maxOffset(plain, reference) << " m with every closure believed");
  }
}

TEST_CASE("two closures agree when their cycle through the odometry chain closes within its doubt") {
  const ChainPose i{planarPose(0, 0, 0), 0.0, 0}, k{planarPose(2, 0, 0), 2.0, 0};
  // Later on the chain (drifted: its frame is not i's), j and then l 2 m on.
  const ChainPose j{planarPose(30, 1, 3.0), 40.0, 0};
  const ChainPose l_on_chain{j.T_chain_vertex * planarPose(2, 0, 0), 42.0, 0};
  // j 0.1 m beside i, l 0.1 m beside k: both sides of the cycle i -> l agree.
  Edge a, b;
  a.T_from_to = planarPose(0, 0.1, 0);
  b.T_from_to = planarPose(0, 0.1, 0);
  const ConsistencyConfig config;
  CHECK(closuresAgree(a, b, i, j, k, l_on_chain, config));
  // b 1.5 m off along the corridor: a repeated doorway, not the same place.
  Edge off = b;
  off.T_from_to = planarPose(1.5, 0.1, 0);
  CHECK_FALSE(closuresAgree(a, off, i, j, k, l_on_chain, config));
  // The same disagreement 200 m of path apart is within the chain's doubt.
  ChainPose far = l_on_chain;
  far.path_m = 240.0;
  CHECK(closuresAgree(a, off, i, j, k, far, config));
}

TEST_CASE("the odometry chain composes the odometry edges, an unreached vertex is a component of its own") {
  PoseGraph g;
  g.addVertex(0, planarPose(5, 5, 0), true);
  g.addVertex(1, planarPose(0, 0, 0));
  g.addVertex(2, planarPose(0, 0, 0));
  Edge e;
  e.from = 0, e.to = 1, e.kind = EdgeKind::kOdometry, e.T_from_to = planarPose(1, 0, 1.5707963);
  g.addEdge(e);
  const auto chain = odometryChain(g);
  REQUIRE(chain.size() == 3);
  CHECK(chain[1].T_chain_vertex.translation().x() == Approx(6.0));
  CHECK(chain[1].path_m == Approx(1.0));
  CHECK(chain[1].component == chain[0].component);
  CHECK(chain[2].component != chain[0].component);
}
