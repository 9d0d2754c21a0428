#include "tslam/geometry/rotation.hpp"
#include "tslam/graph/initialisation.hpp"

#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>

#include "tslam/graph/sesync.hpp"

namespace tslam::graph {

namespace {

struct Incidence {
  std::size_t other;
  std::size_t edge;
};

std::vector<std::vector<Incidence>> adjacency(const PoseGraph& g) {
  std::vector<std::vector<Incidence>> adj(g.vertices().size());
  for (std::size_t k = 0; k < g.edges().size(); ++k) {
    const std::size_t a = g.vertexIndex(g.edges()[k].from), b = g.vertexIndex(g.edges()[k].to);
    adj[a].push_back({b, k});
    adj[b].push_back({a, k});
  }
  return adj;
}

bool isOdometry(const Edge& e) { return e.kind == EdgeKind::kOdometry || std::abs(e.to - e.from) == 1; }

Eigen::Matrix3d projectToSo3(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

Eigen::Isometry3d normalised(const Eigen::Isometry3d& T, Dimension dim) {
  Eigen::Isometry3d out = T;
  out.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  if (dim == Dimension::kSE2) {
    out.linear() =
        geometry::rotationZ(geometry::yawOf(T.linear()));
    out.translation().z() = 0.0;
  }
  return out;
}

// Fixed vertices, plus the first vertex of every component without one.
std::vector<bool> chordalAnchors(const PoseGraph& g, const std::vector<std::vector<Incidence>>& adj) {
  const std::size_t n = g.vertices().size();
  std::vector<int> component(n, -1);
  std::vector<bool> anchor(n, false), component_anchored;
  for (std::size_t s = 0; s < n; ++s) {
    if (component[s] >= 0) continue;
    const int c = static_cast<int>(component_anchored.size());
    component_anchored.push_back(false);
    std::vector<std::size_t> stack{s};
    component[s] = c;
    while (!stack.empty()) {
      const std::size_t v = stack.back();
      stack.pop_back();
      if (g.vertices()[v].fixed) anchor[v] = true, component_anchored[c] = true;
      for (const Incidence& inc : adj[v])
        if (component[inc.other] < 0) component[inc.other] = c, stack.push_back(inc.other);
    }
  }
  for (std::size_t v = 0; v < n; ++v)
    if (!component_anchored[component[v]]) anchor[v] = true, component_anchored[component[v]] = true;
  return anchor;
}

// Solves the normal equations N X = B assembled from triplets.
Eigen::MatrixXd solveNormal(Eigen::Index n, const std::vector<Eigen::Triplet<double>>& N_entries,
                            const Eigen::MatrixXd& B) {
  Eigen::SparseMatrix<double> N(n, n);
  N.setFromTriplets(N_entries.begin(), N_entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(N);
  if (ldlt.info() != Eigen::Success) throw std::runtime_error("chordal initialisation: singular linear system");
  return ldlt.solve(B);
}

void addBlock(std::vector<Eigen::Triplet<double>>& t, Eigen::Index r, Eigen::Index c, const Eigen::Matrix3d& M) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      if (M(a, b) != 0.0) t.emplace_back(r + a, c + b, M(a, b));
}

// Rotations: each row of R_j equals R_ij^T times the same row of R_i; all
// three rows share one normal matrix. X block v holds R_v^T.
std::vector<Eigen::Matrix3d> chordalRotations(const PoseGraph& g, const std::vector<int>& unknown, Eigen::Index m) {
  std::vector<Eigen::Triplet<double>> N;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3 * m, 3);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (const Edge& e : g.edges()) {
    const double kappa = sesyncWeights(e, g.dimension()).kappa;
    const Eigen::Matrix3d M = e.T_from_to.linear().transpose();
    const int i = unknown[g.vertexIndex(e.from)], j = unknown[g.vertexIndex(e.to)];
    const Eigen::Matrix3d& Ri = g.estimate(e.from).linear();
    const Eigen::Matrix3d& Rj = g.estimate(e.to).linear();
    if (i >= 0) addBlock(N, 3 * i, 3 * i, kappa * I);
    if (j >= 0) addBlock(N, 3 * j, 3 * j, kappa * I);
    if (i >= 0 && j >= 0) {
      addBlock(N, 3 * i, 3 * j, -kappa * M.transpose());
      addBlock(N, 3 * j, 3 * i, -kappa * M);
    } else if (j >= 0) {
      B.block<3, 3>(3 * j, 0) += kappa * M * Ri.transpose();
    } else if (i >= 0) {
      B.block<3, 3>(3 * i, 0) += kappa * M.transpose() * Rj.transpose();
    }
  }
  const Eigen::MatrixXd X = solveNormal(3 * m, N, B);
  std::vector<Eigen::Matrix3d> R(m);
  for (Eigen::Index v = 0; v < m; ++v) R[v] = projectToSo3(X.block<3, 3>(3 * v, 0).transpose());
  return R;
}

// Translations with rotations held: t_j - t_i = R_i t_ij, a weighted Laplacian.
Eigen::MatrixXd chordalTranslations(const PoseGraph& g, const std::vector<int>& unknown, Eigen::Index m) {
  std::vector<Eigen::Triplet<double>> L;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(m, 3);
  for (const Edge& e : g.edges()) {
    const double tau = sesyncWeights(e, g.dimension()).tau;
    const Eigen::Isometry3d& Ti = g.estimate(e.from);
    const Eigen::Isometry3d& Tj = g.estimate(e.to);
    const Eigen::RowVector3d c = (Ti.linear() * e.T_from_to.translation()).transpose();
    const int i = unknown[g.vertexIndex(e.from)], j = unknown[g.vertexIndex(e.to)];
    if (i >= 0) L.emplace_back(i, i, tau);
    if (j >= 0) L.emplace_back(j, j, tau);
    if (i >= 0 && j >= 0) {
      L.emplace_back(i, j, -tau), L.emplace_back(j, i, -tau);
      B.row(j) += tau * c, B.row(i) -= tau * c;
    } else if (j >= 0) {
      B.row(j) += tau * (Ti.translation().transpose() + c);
    } else if (i >= 0) {
      B.row(i) += tau * (Tj.translation().transpose() - c);
    }
  }
  return solveNormal(m, L, B);
}

}  // namespace

SpanningTreeReport composeSpanningTree(PoseGraph& graph, std::vector<bool> known) {
  const std::size_t n = graph.vertices().size();
  known.resize(n, false);
  const auto adj = adjacency(graph);
  constexpr int kUnreached = std::numeric_limits<int>::max();
  std::vector<int> dist(n, kUnreached);
  std::vector<bool> done(n, false);
  std::deque<std::size_t> queue;
  SpanningTreeReport report;
  // 0-1 BFS: odometry edges cost 0, loop closures 1, so the tree follows the
  // odometry chain wherever it can.
  auto drain = [&] {
    while (!queue.empty()) {
      const std::size_t v = queue.front();
      queue.pop_front();
      if (done[v]) continue;
      done[v] = true;
      for (const Incidence& inc : adj[v]) {
        const Edge& e = graph.edges()[inc.edge];
        const int cost = dist[v] + (isOdometry(e) ? 0 : 1);
        if (done[inc.other] || cost >= dist[inc.other]) continue;
        dist[inc.other] = cost;
        const Eigen::Isometry3d T = e.from == graph.vertices()[v].id ? graph.estimate(e.from) * e.T_from_to
                                                                     : graph.estimate(e.to) * e.T_from_to.inverse();
        graph.setEstimate(graph.vertices()[inc.other].id, normalised(T, graph.dimension()));
        if (cost == dist[v])
          queue.push_front(inc.other);
        else
          queue.push_back(inc.other);
      }
    }
  };
  for (std::size_t v = 0; v < n; ++v)
    if (known[v]) dist[v] = 0, queue.push_back(v);
  drain();
  for (std::size_t v = 0; v < n; ++v) {
    if (done[v]) continue;
    graph.setEstimate(graph.vertices()[v].id, Eigen::Isometry3d::Identity());
    ++report.roots;
    dist[v] = 0;
    queue.push_back(v);
    drain();
  }
  for (std::size_t v = 0; v < n; ++v) report.composed += known[v] ? 0 : 1;
  report.composed -= report.roots;
  return report;
}

void chordalInitialise(PoseGraph& graph) {
  const auto adj = adjacency(graph);
  const std::vector<bool> anchor = chordalAnchors(graph, adj);
  std::vector<int> unknown(graph.vertices().size(), -1);
  Eigen::Index m = 0;
  for (std::size_t v = 0; v < anchor.size(); ++v)
    if (!anchor[v]) unknown[v] = static_cast<int>(m++);
  if (m == 0) return;
  const std::vector<Eigen::Matrix3d> R = chordalRotations(graph, unknown, m);
  for (std::size_t v = 0; v < anchor.size(); ++v) {
    if (unknown[v] < 0) continue;
    Eigen::Isometry3d T = graph.vertices()[v].T_world_vertex;
    T.linear() = R[unknown[v]];
    graph.setEstimate(graph.vertices()[v].id, normalised(T, graph.dimension()));
  }
  const Eigen::MatrixXd t = chordalTranslations(graph, unknown, m);
  for (std::size_t v = 0; v < anchor.size(); ++v) {
    if (unknown[v] < 0) continue;
    Eigen::Isometry3d T = graph.vertices()[v].T_world_vertex;
    T.translation() = t.row(unknown[v]).transpose();
    graph.setEstimate(graph.vertices()[v].id, normalised(T, graph.dimension()));
  }
}

BestStartSummary optimizeFromBestStart(PoseGraph& graph, const LmOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  auto msSince = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
  };
  BestStartSummary out;
  out.given_initial_cost = graph.robustCost();
  PoseGraph chordal = graph;
  OptimizeSummary from_chordal;
  out.chordal_cost = std::numeric_limits<double>::infinity();
  try {
    chordalInitialise(chordal);
    out.chordal_ms = msSince(start);
    from_chordal = chordal.optimize(options);
    if (std::isfinite(from_chordal.cost_final)) out.chordal_cost = from_chordal.cost_final;
    out.solves = 1;
  } catch (const std::exception&) {
    // A relaxation that cannot be solved (a singular rotation system):
    // the given estimate is the only start.
  }
  if (out.solves == 0 || out.given_initial_cost < out.chordal_cost) {
    const OptimizeSummary from_given = graph.optimize(options);
    ++out.solves;
    if (out.solves == 1 || from_given.cost_final <= out.chordal_cost) {
      out.summary = from_given;
      out.start = "given";
      out.summary.solve_ms = msSince(start);
      return out;
    }
  }
  graph = std::move(chordal);
  out.summary = from_chordal;
  out.start = "chordal";
  out.summary.solve_ms = msSince(start);
  return out;
}

}  // namespace tslam::graph
