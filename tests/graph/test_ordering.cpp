// Block fill-reducing ordering: the symbolic work count against a dense
// elimination, and the chosen ordering against the natural one.
#include <algorithm>
#include <catch2/catch.hpp>
#include <numeric>
#include <random>

#include "ordering.hpp"

using tslam::graph::detail::BlockPattern;

namespace {

// Eliminates a dense boolean copy of the pattern in `order` and counts
// sum_j (1 + nonzeros below the diagonal of column j)^2.
double denseEliminationWork(const BlockPattern& p, const std::vector<int>& order) {
  const int n = p.blocks;
  std::vector<int> position(n);
  for (int k = 0; k < n; ++k) position[order[k]] = k;
  std::vector<std::vector<bool>> nz(n, std::vector<bool>(n, false));
  for (auto [a, b] : p.pairs) nz[position[a]][position[b]] = nz[position[b]][position[a]] = true;
  double work = 0.0;
  for (int j = 0; j < n; ++j) {
    std::vector<int> below;
    for (int i = j + 1; i < n; ++i)
      if (nz[i][j]) below.push_back(i);
    for (int a : below)
      for (int b : below) nz[a][b] = true;
    work += (1.0 + static_cast<double>(below.size())) * (1.0 + static_cast<double>(below.size()));
  }
  return work;
}

BlockPattern randomGraph(int blocks, int extra_edges, unsigned seed) {
  BlockPattern p;
  p.blocks = blocks;
  std::mt19937 rng(seed);
  for (int v = 1; v < blocks; ++v) p.pairs.emplace_back(v - 1, v);  // a chain, like odometry
  std::uniform_int_distribution<int> pick(0, blocks - 1);
  for (int e = 0; e < extra_edges; ++e) p.pairs.emplace_back(pick(rng), pick(rng));  // self pairs allowed
  return p;
}

BlockPattern grid(int side) {
  BlockPattern p;
  p.blocks = side * side;
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c) {
      if (c + 1 < side) p.pairs.emplace_back(r * side + c, r * side + c + 1);
      if (r + 1 < side) p.pairs.emplace_back(r * side + c, (r + 1) * side + c);
    }
  return p;
}

}  // namespace

TEST_CASE("block factor work equals a dense symbolic elimination") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const BlockPattern p = randomGraph(60, 40, seed);
    std::vector<int> order(p.blocks);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), std::mt19937(seed));
    CHECK(tslam::graph::detail::blockFactorWork(p, order) == Approx(denseEliminationWork(p, order)));
  }
}

TEST_CASE("the fill-reducing ordering is a permutation that beats the natural order on a grid") {
  const BlockPattern p = grid(20);
  const std::vector<int> order = tslam::graph::detail::fillReducingOrdering(p);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> natural(p.blocks);
  std::iota(natural.begin(), natural.end(), 0);
  REQUIRE(sorted == natural);
  const double chosen = tslam::graph::detail::blockFactorWork(p, order);
  CHECK(chosen == Approx(denseEliminationWork(p, order)));
  CHECK(chosen < 0.7 * tslam::graph::detail::blockFactorWork(p, natural));
  CHECK(tslam::graph::detail::fillReducingOrdering(BlockPattern{}).empty());
}
