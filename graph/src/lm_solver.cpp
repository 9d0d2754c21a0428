// Sparse Levenberg-Marquardt on the pose-graph manifold: block-sparse
// normal equations, sparse Cholesky (sparse_cholesky.hpp) on a block fill-reducing
// ordering (ordering.hpp),
// Nielsen's damping update (Madsen, Nielsen & Tingleff, "Methods for
// non-linear least squares problems", 2004, eq. 2.21) with a decrease that
// grows over runs of near-exact steps (runLm).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "ordering.hpp"
#include "solver_cache.hpp"
#include "tslam/graph/residuals.hpp"

namespace tslam::graph {

namespace {

using Cache = PoseGraph::SolverCache;

struct Se3Model {
  static constexpr int D = 6;
  using Pose = Se3Pose;
  static Pose pose(const Eigen::Isometry3d& T) { return toSe3(T); }
  static Eigen::Isometry3d isometry(const Pose& p) { return fromSe3(p); }
  static Vector6d error(const Pose& a, const Pose& b, const Pose& z, Matrix6d* Ja, Matrix6d* Jb) {
    return se3Error(a, b, z, Ja, Jb);
  }
  static Pose retract(const Pose& p, const Vector6d& d) { return graph::retract(p, d); }
};

struct Se2Model {
  static constexpr int D = 3;
  using Pose = Se2Pose;
  static Pose pose(const Eigen::Isometry3d& T) { return toSe2(T); }
  static Eigen::Isometry3d isometry(const Pose& p) { return fromSe2(p); }
  static Eigen::Vector3d error(const Pose& a, const Pose& b, const Pose& z, Eigen::Matrix3d* Ja, Eigen::Matrix3d* Jb) {
    return se2Error(a, b, z, Ja, Jb);
  }
  static Pose retract(const Pose& p, const Eigen::Vector3d& d) { return graph::retract(p, d); }
};

// Union-find over edges: each component needs a fixed vertex or a prior,
// else its first vertex is held fixed (the gauge).
std::vector<VertexId> gaugeVertices(const PoseGraph& g, const Cache& c) {
  const std::size_t n = g.vertices().size();
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (std::size_t k = 0; k < c.edge_i.size(); ++k) parent[find(c.edge_i[k])] = find(c.edge_j[k]);
  std::vector<bool> anchored(n, false);
  for (std::size_t v = 0; v < n; ++v)
    if (g.vertices()[v].fixed) anchored[find(v)] = true;
  for (int v : c.prior_v) anchored[find(v)] = true;
  std::vector<VertexId> gauge;
  for (std::size_t v = 0; v < n; ++v) {
    const std::size_t root = find(v);
    if (!anchored[root]) {
      anchored[root] = true;
      gauge.push_back(g.vertices()[v].id);
    }
  }
  return gauge;
}

// Fill-reducing block ordering of the free vertices: position[v] for each
// free vertex index.
void orderPositions(const std::vector<int>& free_vertices, const Cache& c, std::vector<int>& position) {
  detail::BlockPattern pattern;
  pattern.blocks = static_cast<int>(free_vertices.size());
  std::vector<int> local(position.size(), -1);
  for (int k = 0; k < pattern.blocks; ++k) local[free_vertices[k]] = k;
  pattern.pairs.reserve(c.edge_i.size());
  for (std::size_t e = 0; e < c.edge_i.size(); ++e)
    if (const int a = local[c.edge_i[e]], b = local[c.edge_j[e]]; a >= 0 && b >= 0) pattern.pairs.emplace_back(a, b);
  const std::vector<int> order = detail::fillReducingOrdering(pattern);  // order[new] = old
  for (int k = 0; k < pattern.blocks; ++k) position[free_vertices[order[k]]] = k;
}

// Keeps the order of vertices already placed, appends new free ones.
void appendPositions(const std::vector<bool>& held, std::vector<int>& position) {
  std::vector<int> by_position;
  for (std::size_t v = 0; v < position.size(); ++v)
    if (position[v] >= 0 && !held[v]) by_position.push_back(static_cast<int>(v));
  std::sort(by_position.begin(), by_position.end(), [&](int a, int b) { return position[a] < position[b]; });
  std::vector<int> old = position;
  std::fill(position.begin(), position.end(), -1);
  int next = 0;
  for (int v : by_position) position[v] = next++;
  for (std::size_t v = 0; v < position.size(); ++v)
    if (!held[v] && old[v] < 0) position[v] = next++;
}

// (Re)builds what changed since the cache was made; returns true if the
// structure was unchanged (everything reused).
bool updateStructure(const PoseGraph& g, Cache& c, const LmOptions& options, bool& reused_ordering) {
  const std::size_t n = g.vertices().size();
  if (c.analysed && c.vertices == n && c.edges == g.edges().size() && c.priors == g.priors().size() &&
      c.attitude_priors == g.attitudePriors().size())
    return true;
  for (std::size_t e = c.edges; e < g.edges().size(); ++e) {
    c.edge_i.push_back(static_cast<int>(g.vertexIndex(g.edges()[e].from)));
    c.edge_j.push_back(static_cast<int>(g.vertexIndex(g.edges()[e].to)));
  }
  for (std::size_t p = c.priors; p < g.priors().size(); ++p)
    c.prior_v.push_back(static_cast<int>(g.vertexIndex(g.priors()[p].vertex)));
  for (std::size_t p = c.attitude_priors; p < g.attitudePriors().size(); ++p)
    c.attitude_v.push_back(static_cast<int>(g.vertexIndex(g.attitudePriors()[p].vertex)));
  c.gauge_fixed = gaugeVertices(g, c);
  std::vector<bool> held(n, false);
  std::vector<int> free_vertices;
  for (std::size_t v = 0; v < n; ++v) held[v] = g.vertices()[v].fixed;
  for (VertexId id : c.gauge_fixed) held[g.vertexIndex(id)] = true;
  for (std::size_t v = 0; v < n; ++v)
    if (!held[v]) free_vertices.push_back(static_cast<int>(v));
  const bool grew_little = c.analysed && static_cast<double>(n) <= (1.0 + options.reorder_growth_fraction) *
                                                                       static_cast<double>(c.vertices_at_full_ordering);
  c.position.resize(n, -1);
  reused_ordering = grew_little;
  if (grew_little) {
    appendPositions(held, c.position);
  } else {
    std::fill(c.position.begin(), c.position.end(), -1);
    orderPositions(free_vertices, c, c.position);
    c.vertices_at_full_ordering = n;
  }
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(c.edge_i.size());
  for (std::size_t e = 0; e < c.edge_i.size(); ++e) {
    const int a = c.position[c.edge_i[e]], b = c.position[c.edge_j[e]];
    if (a >= 0 && b >= 0) pairs.emplace_back(a, b);
  }
  c.system.build(g.vertexDof(), static_cast<int>(free_vertices.size()), std::move(pairs));
  c.edge_ii.clear(), c.edge_jj.clear(), c.edge_ij.clear(), c.prior_jj.clear(), c.attitude_jj.clear();
  for (std::size_t e = 0; e < c.edge_i.size(); ++e) {
    const int a = c.position[c.edge_i[e]], b = c.position[c.edge_j[e]];
    c.edge_ii.push_back(c.system.slot(a, a));
    c.edge_jj.push_back(c.system.slot(b, b));
    c.edge_ij.push_back(a >= 0 && b >= 0 ? c.system.slot(a, b) : detail::BlockSlot{});
  }
  for (int v : c.prior_v) c.prior_jj.push_back(c.system.slot(c.position[v], c.position[v]));
  for (int v : c.attitude_v) c.attitude_jj.push_back(c.system.slot(c.position[v], c.position[v]));
  c.cholesky.analyzePattern(c.system.matrix(), g.vertexDof());
  c.vertices = n, c.edges = g.edges().size(), c.priors = g.priors().size();
  c.attitude_priors = g.attitudePriors().size();
  c.analysed = true;
  return false;
}

template <class M>
class LmProblem {
 public:
  static constexpr int D = M::D;
  using Pose = typename M::Pose;
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;

  LmProblem(const PoseGraph& g, Cache& c) : cache_(c) {
    for (const Vertex& v : g.vertices()) poses_.push_back(M::pose(v.T_world_vertex));
    for (const Edge& e : g.edges())
      measurements_.push_back({M::pose(e.T_from_to), e.information.topLeftCorner<D, D>(), e.kernel});
    for (const Prior& p : g.priors())
      priors_.push_back({M::pose(p.T_world_vertex), p.information.topLeftCorner<D, D>(), p.kernel});
    attitudes_ = g.attitudePriors();  // SE(3) only (addAttitudePrior refuses them in SE(2) graphs)
  }

  // Robust cost and plain chi2 at `poses`.
  std::pair<double, double> evaluate(const std::vector<Pose>& poses) const {
    double cost = 0.0, chi2 = 0.0;
    auto add = [&](const Measurement& m, const Vec& e) {
      const double s = e.dot(m.information * e);
      chi2 += s;
      cost += m.kernel.rho(s);
    };
    for (std::size_t k = 0; k < measurements_.size(); ++k)
      add(measurements_[k],
          M::error(poses[cache_.edge_i[k]], poses[cache_.edge_j[k]], measurements_[k].Z, nullptr, nullptr));
    for (std::size_t k = 0; k < priors_.size(); ++k)
      add(priors_[k], M::error(origin_, poses[cache_.prior_v[k]], priors_[k].Z, nullptr, nullptr));
    if constexpr (D == 6) {
      for (std::size_t k = 0; k < attitudes_.size(); ++k) {
        const Eigen::Vector2d e = attitudeError(poses[cache_.attitude_v[k]], attitudes_[k].up_vertex);
        const double s = e.dot(attitudes_[k].information * e);
        chi2 += s;
        cost += attitudes_[k].kernel.rho(s);
      }
    }
    return {cost, chi2};
  }

  // H (upper blocks, in the cache's matrix) and g at poses_, IRLS-weighted.
  void linearise(Eigen::VectorXd& gradient) {
    Eigen::SparseMatrix<double>& H = cache_.system.matrix();
    double* values = H.valuePtr();
    std::fill(values, values + H.nonZeros(), 0.0);
    gradient.setZero(H.rows());
    Mat Ji, Jj;
    for (std::size_t k = 0; k < measurements_.size(); ++k) {
      const int i = cache_.edge_i[k], j = cache_.edge_j[k];
      const int pi = cache_.position[i], pj = cache_.position[j];
      if (pi < 0 && pj < 0) continue;
      const Measurement& m = measurements_[k];
      const Vec e = M::error(poses_[i], poses_[j], m.Z, &Ji, &Jj);
      const Mat W = m.kernel.weight(e.dot(m.information * e)) * m.information;
      if (pi >= 0) {
        const Eigen::Matrix<double, D, D> JiW = Ji.transpose() * W;
        Block::template block<D>(values, cache_.edge_ii[k]).noalias() += JiW * Ji;
        gradient.template segment<D>(pi * D).noalias() += JiW * e;
        if (pj >= 0) {
          const detail::BlockSlot& s = cache_.edge_ij[k];
          if (s.transposed)
            Block::template block<D>(values, s).noalias() += Jj.transpose() * JiW.transpose();
          else
            Block::template block<D>(values, s).noalias() += JiW * Jj;
        }
      }
      if (pj >= 0) {
        const Mat JjW = Jj.transpose() * W;
        Block::template block<D>(values, cache_.edge_jj[k]).noalias() += JjW * Jj;
        gradient.template segment<D>(pj * D).noalias() += JjW * e;
      }
    }
    for (std::size_t k = 0; k < priors_.size(); ++k) {
      const int v = cache_.prior_v[k], pv = cache_.position[v];
      if (pv < 0) continue;
      const Measurement& m = priors_[k];
      const Vec e = M::error(origin_, poses_[v], m.Z, nullptr, &Jj);
      const Mat JjW = Jj.transpose() * (m.kernel.weight(e.dot(m.information * e)) * m.information);
      Block::template block<D>(values, cache_.prior_jj[k]).noalias() += JjW * Jj;
      gradient.template segment<D>(pv * D).noalias() += JjW * e;
    }
    if constexpr (D == 6) lineariseAttitudes(values, gradient);
  }

  std::vector<Pose> retracted(const Eigen::VectorXd& delta) const {
    std::vector<Pose> out = poses_;
    for (std::size_t v = 0; v < poses_.size(); ++v)
      if (const int p = cache_.position[v]; p >= 0) out[v] = M::retract(poses_[v], delta.template segment<D>(p * D));
    return out;
  }

  double stateNorm() const {
    double sq = 0.0;
    for (std::size_t v = 0; v < poses_.size(); ++v)
      if (cache_.position[v] >= 0) sq += poses_[v].t.squaredNorm();
    return std::sqrt(sq);
  }

  std::vector<Pose>& poses() { return poses_; }

 private:
  void lineariseAttitudes(double* values, Eigen::VectorXd& gradient) const {
    Eigen::Matrix<double, 2, 6> J;
    for (std::size_t k = 0; k < attitudes_.size(); ++k) {
      const int v = cache_.attitude_v[k], pv = cache_.position[v];
      if (pv < 0) continue;
      const AttitudePrior& a = attitudes_[k];
      const Eigen::Vector2d e = attitudeError(poses_[v], a.up_vertex, &J);
      const Eigen::Matrix<double, 6, 2> JW = J.transpose() * (a.kernel.weight(e.dot(a.information * e)) * a.information);
      Block::template block<6>(values, cache_.attitude_jj[k]).noalias() += JW * J;
      gradient.template segment<6>(pv * 6).noalias() += JW * e;
    }
  }

  using Block = detail::BlockSystem;
  struct Measurement {
    Pose Z;
    Mat information;
    RobustKernel kernel;
  };
  Cache& cache_;
  std::vector<Pose> poses_;
  std::vector<Measurement> measurements_, priors_;
  std::vector<AttitudePrior> attitudes_;
  Pose origin_{};
};

template <class M>
void runLm(LmProblem<M>& problem, Cache& cache, const LmOptions& options, OptimizeSummary& summary) {
  std::tie(summary.cost_initial, summary.chi2_initial) = problem.evaluate(problem.poses());
  summary.cost_final = summary.cost_initial, summary.chi2_final = summary.chi2_initial;
  const Eigen::SparseMatrix<double>& H = cache.system.matrix();
  if (H.rows() == 0) {
    summary.termination = Termination::kNothingToOptimise;
    return;
  }
  Eigen::SparseMatrix<double> H_damped;
  Eigen::VectorXd gradient, damping(H.rows());
  double lambda = options.initial_lambda, nu = 2.0, mu = 3.0, cost = summary.cost_initial;
  bool linearise = true;
  const auto& diagonal = cache.system.diagonalIndices();
  for (summary.iterations = 0; summary.iterations < options.max_iterations;) {
    if (linearise) {
      problem.linearise(gradient);
      if (gradient.cwiseAbs().maxCoeff() <= options.gradient_tolerance) {
        summary.termination = Termination::kGradientTolerance;
        return;
      }
      H_damped = H;
      for (Eigen::Index k = 0; k < H.rows(); ++k)
        damping[k] = std::clamp(H.valuePtr()[diagonal[k]], options.min_diagonal, 1e32);
      linearise = false;
    }
    ++summary.iterations;
    std::copy(H.valuePtr(), H.valuePtr() + H.nonZeros(), H_damped.valuePtr());
    for (Eigen::Index k = 0; k < H.rows(); ++k) H_damped.valuePtr()[diagonal[k]] += lambda * damping[k];
    bool accepted = false;
    if (cache.cholesky.factorize(H_damped)) {
      const Eigen::VectorXd delta = cache.cholesky.solve(-gradient);
      if (delta.norm() <= options.parameter_tolerance * (problem.stateNorm() + options.parameter_tolerance)) {
        summary.termination = Termination::kParameterTolerance;
        return;
      }
      std::vector<typename M::Pose> candidate = problem.retracted(delta);
      const auto [new_cost, new_chi2] = problem.evaluate(candidate);
      const double predicted = -gradient.dot(delta) + lambda * delta.dot(damping.cwiseProduct(delta));
      const double gain = (cost - new_cost) / predicted;
      if (std::isfinite(new_cost) && predicted > 0 && gain > 0) {
        accepted = true;
        const double decrease = cost - new_cost;
        problem.poses() = std::move(candidate);
        cost = new_cost;
        summary.cost_final = new_cost, summary.chi2_final = new_chi2;
        ++summary.accepted_steps;
        // Nielsen's factor, bounded by 1/mu instead of 1/3: mu = 3, 6, 12, ...
        // over consecutive steps whose factor is below 1/3 (gain > 0.94: the
        // model was near exact, the damping only kept the step short), as nu
        // doubles over consecutive rejections.
        const double factor = 1.0 - std::pow(2.0 * gain - 1.0, 3);
        lambda = std::max(1e-15, lambda * std::max(1.0 / mu, factor));
        mu = factor <= 1.0 / 3.0 ? 2.0 * mu : 3.0;
        nu = 2.0;
        linearise = true;
        if (decrease <= options.function_tolerance * cost) {
          summary.termination = Termination::kFunctionTolerance;
          return;
        }
      }
    } else if (lambda >= options.max_lambda) {
      summary.termination = Termination::kLinearSolverFailed;
      return;
    }
    if (!accepted) {
      mu = 3.0;
      lambda *= nu;
      nu *= 2.0;
      if (lambda > options.max_lambda) {
        summary.termination = Termination::kNoProgress;
        return;
      }
    }
  }
  summary.termination = Termination::kMaxIterations;
}

template <class M>
void optimizeWith(PoseGraph& g, Cache& cache, const LmOptions& options, OptimizeSummary& summary) {
  LmProblem<M> problem(g, cache);
  runLm(problem, cache, options, summary);
  for (std::size_t v = 0; v < g.vertices().size(); ++v)
    if (cache.position[v] >= 0) g.setEstimate(g.vertices()[v].id, M::isometry(problem.poses()[v]));
}

template <class M>
std::vector<Eigen::MatrixXd> covariancesWith(const PoseGraph& g, const std::vector<VertexId>& ids) {
  constexpr int D = M::D;
  Cache cache;
  bool reused = false;
  updateStructure(g, cache, LmOptions{}, reused);
  LmProblem<M> problem(g, cache);
  Eigen::VectorXd gradient;
  problem.linearise(gradient);
  std::vector<Eigen::MatrixXd> out(ids.size(), Eigen::MatrixXd::Zero(D, D));
  if (cache.system.blocks() == 0) return out;
  if (!cache.cholesky.factorize(cache.system.matrix()))
    throw std::runtime_error("marginal covariance: the information matrix is singular");
  constexpr std::size_t kChunk = 32;  // right-hand sides per solve, bounds memory
  const Eigen::Index n = cache.system.matrix().rows();
  for (std::size_t first = 0; first < ids.size(); first += kChunk) {
    const std::size_t count = std::min(kChunk, ids.size() - first);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, D * static_cast<Eigen::Index>(count));
    for (std::size_t k = 0; k < count; ++k)
      if (const int p = cache.position[g.vertexIndex(ids[first + k])]; p >= 0)
        rhs.block<D, D>(p * D, D * k).setIdentity();
    const Eigen::MatrixXd columns = cache.cholesky.solve(rhs);
    for (std::size_t k = 0; k < count; ++k)
      if (const int p = cache.position[g.vertexIndex(ids[first + k])]; p >= 0)
        out[first + k] = columns.block<D, D>(p * D, D * k);
  }
  return out;
}

}  // namespace

OptimizeSummary PoseGraph::optimize(const LmOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!cache_) cache_ = std::make_unique<SolverCache>();
  OptimizeSummary summary;
  summary.reused_symbolic = updateStructure(*this, *cache_, options, summary.reused_ordering);
  summary.reused_ordering = summary.reused_ordering || summary.reused_symbolic;
  summary.gauge_fixed = cache_->gauge_fixed;
  if (dimension_ == Dimension::kSE2)
    optimizeWith<Se2Model>(*this, *cache_, options, summary);
  else
    optimizeWith<Se3Model>(*this, *cache_, options, summary);
  summary.solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

std::vector<Eigen::MatrixXd> PoseGraph::marginalCovariances(const std::vector<VertexId>& ids) const {
  for (VertexId id : ids) vertexIndex(id);  // throws on unknown ids
  return dimension_ == Dimension::kSE2 ? covariancesWith<Se2Model>(*this, ids) : covariancesWith<Se3Model>(*this, ids);
}

std::vector<Eigen::Matrix3d> PoseGraph::positionCovariancesWorld(const std::vector<VertexId>& ids) const {
  const std::vector<Eigen::MatrixXd> tangent = marginalCovariances(ids);
  std::vector<Eigen::Matrix3d> out(ids.size(), Eigen::Matrix3d::Zero());
  const int position_dof = dimension_ == Dimension::kSE2 ? 2 : 3;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    // T <- (t + R dt, ...): world position covariance is R Sigma_dt R^T.
    const Eigen::Matrix3d R = estimate(ids[k]).linear();
    Eigen::Matrix3d sigma_body = Eigen::Matrix3d::Zero();
    sigma_body.topLeftCorner(position_dof, position_dof) = tangent[k].topLeftCorner(position_dof, position_dof);
    out[k] = R * sigma_body * R.transpose();
  }
  return out;
}

}  // namespace tslam::graph
