#include "tslam/graph/loop_consistency.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace tslam::graph {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Variance of the cycle's translation: both closures' own, and per side of
// the chain its random walk (s^2 d), its heading walk turned sideways
// (k^2 d^3 / 3), its systematic heading drift turned sideways, and a
// closure's rotation doubt over that lever.
double translationVariance(double d1_m, double d2_m, const ConsistencyConfig& c) {
  const double s = c.chain_sigma_per_sqrt_m, k = c.chain_sigma_deg_per_sqrt_m * kDegToRad;
  const double r = c.closure_sigma_deg * kDegToRad;
  const double drift = c.chain_drift_deg_per_m * kDegToRad;
  double variance = 2.0 * c.closure_sigma_m * c.closure_sigma_m;
  for (const double d : {d1_m, d2_m}) {
    const double systematic = drift * d * d / 2.0;
    variance += s * s * d + k * k * d * d * d / 3.0 + systematic * systematic + r * d * r * d;
  }
  return variance;
}

double rotationVariance(double d1_m, double d2_m, const ConsistencyConfig& c) {
  const double k = c.chain_sigma_deg_per_sqrt_m * kDegToRad, r = c.closure_sigma_deg * kDegToRad;
  const double drift = c.chain_drift_deg_per_m * kDegToRad;
  return 2.0 * r * r + k * k * (d1_m + d2_m) + drift * drift * (d1_m * d1_m + d2_m * d2_m);
}

// Closures removed one at a time, the one with the most disagreements among
// those left first (ties: the fewer agreements, then the later one), until
// no two left disagree.
std::vector<std::size_t> greedyRemoval(const std::vector<std::vector<std::size_t>>& conflicts,
                                       const std::vector<std::size_t>& agreements) {
  std::vector<std::size_t> count(conflicts.size());
  for (std::size_t i = 0; i < conflicts.size(); ++i) count[i] = conflicts[i].size();
  std::vector<bool> removed(conflicts.size(), false);
  std::vector<std::size_t> out;
  for (;;) {
    std::size_t worst = conflicts.size();
    for (std::size_t i = 0; i < conflicts.size(); ++i) {
      if (removed[i] || count[i] == 0) continue;
      if (worst == conflicts.size() || count[i] > count[worst] ||
          (count[i] == count[worst] && agreements[i] <= agreements[worst]))
        worst = i;
    }
    if (worst == conflicts.size()) break;
    removed[worst] = true;
    out.push_back(worst);
    for (const std::size_t other : conflicts[worst])
      if (!removed[other]) --count[other];
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

bool closuresAgree(const Edge& a, const Edge& b, const ChainPose& from_a, const ChainPose& to_a,
                   const ChainPose& from_b, const ChainPose& to_b, const ConsistencyConfig& config) {
  // Both sides of the cycle are T_{from_a, to_b}.
  const Eigen::Isometry3d chain_from = from_a.T_chain_vertex.inverse() * from_b.T_chain_vertex;
  const Eigen::Isometry3d chain_to = to_a.T_chain_vertex.inverse() * to_b.T_chain_vertex;
  const Eigen::Isometry3d E = (chain_from * b.T_from_to).inverse() * (a.T_from_to * chain_to);
  const double d1 = std::abs(from_a.path_m - from_b.path_m), d2 = std::abs(to_a.path_m - to_b.path_m);
  const double g = config.gate_sigmas;
  const double angle_rad = Eigen::AngleAxisd(E.linear()).angle();
  return E.translation().squaredNorm() <= g * g * translationVariance(d1, d2, config) &&
         angle_rad * angle_rad <= g * g * rotationVariance(d1, d2, config);
}

ConsistencyResult inconsistentClosures(const std::vector<Edge>& closures, const std::vector<ChainPose>& chain,
                                       const std::vector<std::size_t>& from_index,
                                       const std::vector<std::size_t>& to_index, const ConsistencyConfig& config) {
  const std::size_t n = closures.size();
  // Pairs within max_span_m of each other at both ends: sorted by the path at
  // the later end, each closure meets only the window after it.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return chain[to_index[a]].path_m < chain[to_index[b]].path_m; });
  std::vector<std::vector<std::size_t>> conflicts(n);
  std::vector<std::size_t> agreements(n, 0);
  ConsistencyResult result;
  for (std::size_t p = 0; p < n; ++p) {
    const std::size_t a = order[p];
    const ChainPose &from_a = chain[from_index[a]], &to_a = chain[to_index[a]];
    for (std::size_t q = p + 1; q < n; ++q) {
      const std::size_t b = order[q];
      const ChainPose &from_b = chain[from_index[b]], &to_b = chain[to_index[b]];
      if (to_b.path_m - to_a.path_m > config.max_span_m) break;
      if (from_a.component != from_b.component || to_a.component != to_b.component ||
          std::abs(from_a.path_m - from_b.path_m) > config.max_span_m)
        continue;
      ++result.pairs_compared;
      if (closuresAgree(closures[a], closures[b], from_a, to_a, from_b, to_b, config)) {
        ++agreements[a], ++agreements[b];
        continue;
      }
      ++result.pairs_inconsistent;
      conflicts[a].push_back(b);
      conflicts[b].push_back(a);
    }
  }
  result.rejected = greedyRemoval(conflicts, agreements);
  return result;
}

std::vector<ChainPose> odometryChain(const PoseGraph& graph) {
  const auto& vertices = graph.vertices();
  std::vector<ChainPose> chain(vertices.size());
  std::vector<bool> reached(vertices.size(), false);
  int components = 0;
  for (const Edge& e : graph.edges()) {
    if (e.kind != EdgeKind::kOdometry) continue;
    const std::size_t from = graph.vertexIndex(e.from), to = graph.vertexIndex(e.to);
    if (reached[to]) continue;
    if (!reached[from]) {
      chain[from] = {vertices[from].T_world_vertex, 0.0, components++};
      reached[from] = true;
    }
    chain[to] = {chain[from].T_chain_vertex * e.T_from_to, chain[from].path_m + e.T_from_to.translation().norm(),
                 chain[from].component};
    reached[to] = true;
  }
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (!reached[i]) chain[i] = {vertices[i].T_world_vertex, 0.0, components++};
  return chain;
}

ConsistencyResult switchOffInconsistentLoopClosures(PoseGraph& graph, const ConsistencyConfig& config) {
  std::vector<Edge> closures;
  std::vector<std::size_t> edge_index, from_index, to_index;
  for (std::size_t i = 0; i < graph.edges().size(); ++i) {
    const Edge& e = graph.edges()[i];
    if (e.kind != EdgeKind::kLoopClosure || e.kernel.type == KernelType::kOff) continue;
    closures.push_back(e);
    edge_index.push_back(i);
    from_index.push_back(graph.vertexIndex(e.from));
    to_index.push_back(graph.vertexIndex(e.to));
  }
  ConsistencyResult result = inconsistentClosures(closures, odometryChain(graph), from_index, to_index, config);
  for (std::size_t& r : result.rejected) {
    r = edge_index[r];
    graph.edge(r).kernel = RobustKernel{KernelType::kOff, 0.0};
  }
  return result;
}

OptimizeSummary optimizeGraduated(PoseGraph& graph, const LmOptions& options) {
  std::vector<std::size_t> dcs;
  for (std::size_t i = 0; i < graph.edges().size(); ++i)
    if (graph.edges()[i].kernel.type == KernelType::kDcs) dcs.push_back(i);
  if (dcs.empty()) return graph.optimize(options);
  std::vector<double> phi;
  for (const std::size_t i : dcs) phi.push_back(graph.edges()[i].kernel.width);
  OptimizeSummary summary;
  for (const double factor : {100.0, 10.0, 1.0}) {
    for (std::size_t k = 0; k < dcs.size(); ++k) graph.edge(dcs[k]).kernel.width = phi[k] * factor;
    summary = graph.optimize(options);
  }
  return summary;
}

}  // namespace tslam::graph
