#include "ordering.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>

#ifdef TSLAM_HAVE_SUITESPARSE_AMD
#include <amd.h>
#endif

namespace tslam::graph::detail {

namespace {

// Input relabellings tried (the first is the identity): tie breaks differ.
constexpr int kTieBreaks = 4;

// Symmetric pattern (both triangles, diagonal) under labels: label_of[v].
Eigen::SparseMatrix<double> symmetricPattern(const BlockPattern& p, const std::vector<int>& label_of) {
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(p.blocks + 2 * p.pairs.size());
  for (int v = 0; v < p.blocks; ++v) entries.emplace_back(v, v, 1.0);
  for (auto [a, b] : p.pairs) {
    entries.emplace_back(label_of[a], label_of[b], 1.0);
    entries.emplace_back(label_of[b], label_of[a], 1.0);
  }
  Eigen::SparseMatrix<double> A(p.blocks, p.blocks);
  A.setFromTriplets(entries.begin(), entries.end());
  A.makeCompressed();
  return A;
}

// Orderings (in labels, order[new] = label) of one labelled pattern.
std::vector<std::vector<int>> amdOrderings(const Eigen::SparseMatrix<double>& A) {
  std::vector<std::vector<int>> out;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> perm;
  Eigen::AMDOrdering<int>()(A, perm);  // perm.indices()[new] = old
  out.emplace_back(perm.indices().data(), perm.indices().data() + perm.size());
#ifdef TSLAM_HAVE_SUITESPARSE_AMD
  std::vector<int> order(A.rows());
  double control[AMD_CONTROL], info[AMD_INFO];
  amd_defaults(control);
  if (amd_order(static_cast<int>(A.rows()), A.outerIndexPtr(), A.innerIndexPtr(), order.data(), control, info) >=
      AMD_OK)
    out.push_back(std::move(order));
#endif
  return out;
}

// label_of for tie break `trial`: a fixed pseudo-random relabelling.
std::vector<int> relabelling(int blocks, int trial) {
  std::vector<int> label_of(blocks);
  std::iota(label_of.begin(), label_of.end(), 0);
  std::mt19937 rng(static_cast<std::uint32_t>(trial));
  if (trial > 0)
    for (int k = blocks - 1; k > 0; --k) std::swap(label_of[k], label_of[rng() % static_cast<unsigned>(k + 1)]);
  return label_of;
}

}  // namespace

double blockFactorWork(const BlockPattern& pattern, const std::vector<int>& order) {
  const int n = pattern.blocks;
  std::vector<int> position(n);
  for (int k = 0; k < n; ++k) position[order[k]] = k;
  std::vector<std::vector<int>> above(n);  // above[k]: rows i < k with A(i, k) != 0
  for (auto [a, b] : pattern.pairs) {
    int i = position[a], k = position[b];
    if (i == k) continue;
    if (i > k) std::swap(i, k);
    above[k].push_back(i);
  }
  // Elimination tree (Liu's algorithm with path compression).
  std::vector<int> parent(n, -1), ancestor(n, -1);
  for (int k = 0; k < n; ++k)
    for (int i : above[k])
      while (i != -1 && i < k) {
        const int next = ancestor[i];
        ancestor[i] = k;
        if (next == -1) parent[i] = k;
        i = next;
      }
  // Row k of L is the union of the etree paths from each i in above[k] to k.
  std::vector<int> mark(n, -1);
  std::vector<double> column_count(n, 1.0);
  for (int k = 0; k < n; ++k) {
    mark[k] = k;
    for (int i : above[k])
      for (int j = i; mark[j] != k; j = parent[j]) {
        column_count[j] += 1.0;
        mark[j] = k;
      }
  }
  double work = 0.0;
  for (double c : column_count) work += c * c;
  return work;
}

std::vector<int> fillReducingOrdering(const BlockPattern& pattern) {
  std::vector<int> best;
  if (pattern.blocks == 0) return best;
  double best_work = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < kTieBreaks; ++trial) {
    const std::vector<int> label_of = relabelling(pattern.blocks, trial);
    std::vector<int> vertex_of(pattern.blocks);
    for (int v = 0; v < pattern.blocks; ++v) vertex_of[label_of[v]] = v;
    for (std::vector<int>& order : amdOrderings(symmetricPattern(pattern, label_of))) {
      for (int& v : order) v = vertex_of[v];
      if (const double work = blockFactorWork(pattern, order); work < best_work) {
        best_work = work;
        best = std::move(order);
      }
    }
  }
  return best;
}

}  // namespace tslam::graph::detail
