// Keyframe neighbour search against brute force.
#include <algorithm>
#include <catch2/catch.hpp>

#include "graph_test_util.hpp"
#include "tslam/graph/neighbour_search.hpp"

using namespace tslam::graph;

namespace {

std::vector<VertexId> bruteForce(const PoseGraph& g, const Eigen::Vector3d& q, std::size_t k, double radius,
                                 const std::unordered_set<VertexId>& exclude) {
  std::vector<std::pair<double, VertexId>> all;
  for (const Vertex& v : g.vertices()) {
    const double d = (v.T_world_vertex.translation() - q).norm();
    if (!exclude.count(v.id) && (radius <= 0 || d <= radius)) all.emplace_back(d, v.id);
  }
  std::sort(all.begin(), all.end());
  std::vector<VertexId> out;
  for (std::size_t m = 0; m < std::min(k, all.size()); ++m) out.push_back(all[m].second);
  return out;
}

std::vector<VertexId> ids(const std::vector<Neighbour>& n) {
  std::vector<VertexId> out;
  for (const Neighbour& x : n) out.push_back(x.id);
  return out;
}

}  // namespace

TEST_CASE("k-nearest and radius-at-most-k match brute force, with exclusions") {
  std::mt19937 rng(13);
  PoseGraph g;
  for (int k = 0; k < 500; ++k) g.addVertex(k, test::randomPose(rng, 20.0));
  KeyframeIndex index;
  index.rebuild(g);
  REQUIRE(index.size() == 500);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d q = test::randomPose(rng, 20.0).translation();
    const std::unordered_set<VertexId> exclude{trial, trial + 1, trial + 2};
    CHECK(ids(index.nearest(q, 7, exclude)) == bruteForce(g, q, 7, 0, exclude));
    CHECK(ids(index.withinRadius(q, 15.0, 4, exclude)) == bruteForce(g, q, 4, 15.0, exclude));
    const auto n = index.nearest(q, 3);
    REQUIRE(n.size() == 3);
    CHECK(n[0].distance_m == Approx((g.estimate(n[0].id).translation() - q).norm()));
    CHECK(n[0].distance_m <= n[1].distance_m);
  }
  CHECK(index.withinRadius(Eigen::Vector3d(1e4, 0, 0), 1.0, 5).empty());
}

TEST_CASE("positions added since the last rebuild are found and rebuild picks up optimised positions") {
  PoseGraph g;
  for (int k = 0; k < 10; ++k) g.addVertex(k, test::planarPose(10.0 * k, 0, 0));
  KeyframeIndex index;
  index.rebuild(g);
  index.add(10, Eigen::Vector3d(55, 0, 0));
  CHECK(ids(index.nearest(Eigen::Vector3d(56, 0, 0), 2)) == std::vector<VertexId>{10, 6});
  g.setEstimate(3, test::planarPose(200, 0, 0));
  index.rebuild(g);
  CHECK(index.size() == 10);
  CHECK(ids(index.nearest(Eigen::Vector3d(199, 0, 0), 1)) == std::vector<VertexId>{3});
}
