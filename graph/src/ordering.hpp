#pragma once
// Fill-reducing ordering of the block pattern of the normal equations.
// Minimum-degree orderings break ties by the input order, and on 3D pose
// graphs the fill of the factor depends on the tie breaks and on the AMD
// implementation (Eigen's port of CSparse's cs_amd, SuiteSparse's AMD when
// it was found at build time), neither better everywhere. The ordering is paid
// once per symbolic analysis and reused by every LM iteration, so several
// candidates are computed and the one with the fewest predicted
// factorisation operations (exact block symbolic count) is kept.
#include <utility>
#include <vector>

namespace tslam::graph::detail {

// Undirected block pattern: `blocks` vertices, `pairs` their couplings
// (any order, duplicates and self pairs allowed).
struct BlockPattern {
  int blocks = 0;
  std::vector<std::pair<int, int>> pairs;
};

// Work of a block Cholesky factorisation in this order, up to the block
// size cubed: sum over block columns j of (1 + off-diagonal blocks of L in
// column j)^2. order[new] = old.
double blockFactorWork(const BlockPattern& pattern, const std::vector<int>& order);

// The candidate ordering with the least blockFactorWork; order[new] = old.
std::vector<int> fillReducingOrdering(const BlockPattern& pattern);

}  // namespace tslam::graph::detail
