#pragma once
// The Ceres peer of the benchmark: the same g2o-convention residual
// (translation of E in the measurement frame, vector part of q_E), autodiff,
// LM with SPARSE_NORMAL_CHOLESKY on one thread, the same fixed vertices.
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include <chrono>

#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

struct CeresResult {
  int iterations = 0;
  double solve_ms = 0.0;
  std::string termination;  // Ceres' own termination message
};

namespace ceres_peer {

struct Se3Residual {
  Eigen::Quaterniond q_z;
  Eigen::Vector3d t_z;
  Matrix6d sqrt_info;  // L^T with L L^T = Omega
  template <class T>
  bool operator()(const T* t_a, const T* q_a, const T* t_b, const T* q_b, T* out) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V3> ta(t_a), tb(t_b);
    const Eigen::Map<const Eigen::Quaternion<T>> qa(q_a), qb(q_b);
    const Eigen::Quaternion<T> qz_inv = q_z.conjugate().cast<T>();
    Eigen::Quaternion<T> q_e = qz_inv * (qa.conjugate() * qb);
    const V3 t_e = qz_inv * (qa.conjugate() * (tb - ta) - t_z.cast<T>());
    if (q_e.w() < T(0)) q_e.coeffs() = -q_e.coeffs();
    Eigen::Matrix<T, 6, 1> e;
    e << t_e, q_e.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> residual(out);
    residual = sqrt_info.cast<T>() * e;
    return true;
  }
};

struct Se2Residual {
  double x, y, theta;
  Eigen::Matrix3d sqrt_info;
  template <class T>
  bool operator()(const T* a, const T* b, T* out) const {
    using std::cos, std::sin;
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T ax = cos(a[2]) * dx + sin(a[2]) * dy, ay = -sin(a[2]) * dx + cos(a[2]) * dy;
    const T rx = ax - T(x), ry = ay - T(y);
    T dth = b[2] - a[2] - T(theta);
    dth = dth - T(2 * M_PI) * ceres::floor((dth + T(M_PI)) / T(2 * M_PI));
    Eigen::Matrix<T, 3, 1> e(cos(T(theta)) * rx + sin(T(theta)) * ry, -sin(T(theta)) * rx + cos(T(theta)) * ry, dth);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(out);
    residual = sqrt_info.cast<T>() * e;
    return true;
  }
};

// S with S^T S = Omega from the eigen decomposition: unlike LL^T it exists
// for a PSD Omega with a zero eigenvalue (the reader's nearest-PSD repair).
template <int D>
Eigen::Matrix<double, D, D> squareRoot(const Matrix6d& information) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> eigen(information.topLeftCorner<D, D>());
  return eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * eigen.eigenvectors().transpose();
}

}  // namespace ceres_peer

// Solves `graph` (edges only, no priors) in place; `also_fixed` are held
// constant in addition to the graph's fixed vertices (our gauge choice).
inline CeresResult solveWithCeres(PoseGraph& graph, const std::vector<VertexId>& also_fixed) {
  const bool planar = graph.dimension() == Dimension::kSE2;
  const std::size_t n = graph.vertices().size();
  std::vector<Eigen::Vector3d> t(n);
  std::vector<Eigen::Quaterniond> q(n);
  std::vector<Eigen::Vector3d> xyth(n);
  for (std::size_t v = 0; v < n; ++v) {
    const Eigen::Isometry3d& T = graph.vertices()[v].T_world_vertex;
    t[v] = T.translation(), q[v] = Eigen::Quaterniond(T.linear());
    xyth[v] << T.translation().x(), T.translation().y(), std::atan2(T.linear()(1, 0), T.linear()(0, 0));
  }
  ceres::Problem problem;
  for (const Edge& e : graph.edges()) {
    const std::size_t a = graph.vertexIndex(e.from), b = graph.vertexIndex(e.to);
    if (planar) {
      const Eigen::Matrix3d L = ceres_peer::squareRoot<3>(e.information).transpose();
      auto* cost = new ceres::AutoDiffCostFunction<ceres_peer::Se2Residual, 3, 3, 3>(new ceres_peer::Se2Residual{
          e.T_from_to.translation().x(), e.T_from_to.translation().y(),
          std::atan2(e.T_from_to.linear()(1, 0), e.T_from_to.linear()(0, 0)), L.transpose()});
      problem.AddResidualBlock(cost, nullptr, xyth[a].data(), xyth[b].data());
    } else {
      const Matrix6d L = ceres_peer::squareRoot<6>(e.information).transpose();
      auto* cost = new ceres::AutoDiffCostFunction<ceres_peer::Se3Residual, 6, 3, 4, 3, 4>(new ceres_peer::Se3Residual{
          Eigen::Quaterniond(e.T_from_to.linear()), e.T_from_to.translation(), L.transpose()});
      problem.AddResidualBlock(cost, nullptr, t[a].data(), q[a].coeffs().data(), t[b].data(), q[b].coeffs().data());
    }
  }
  if (!planar)
    for (std::size_t v = 0; v < n; ++v)
      if (problem.HasParameterBlock(q[v].coeffs().data()))
        problem.SetManifold(q[v].coeffs().data(), new ceres::EigenQuaternionManifold);
  auto hold = [&](std::size_t v) {
    for (double* block :
         planar ? std::vector<double*>{xyth[v].data()} : std::vector<double*>{t[v].data(), q[v].coeffs().data()})
      if (problem.HasParameterBlock(block)) problem.SetParameterBlockConstant(block);
  };
  for (std::size_t v = 0; v < n; ++v)
    if (graph.vertices()[v].fixed) hold(v);
  for (VertexId id : also_fixed) hold(graph.vertexIndex(id));

  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.num_threads = 1;
  options.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  const auto start = std::chrono::steady_clock::now();
  ceres::Solve(options, &problem, &summary);
  CeresResult result;
  result.solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.termination = summary.message;
  for (std::size_t v = 0; v < n; ++v) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (planar) {
      T.translation() << xyth[v].x(), xyth[v].y(), 0.0;
      T.linear() = Eigen::AngleAxisd(xyth[v].z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else {
      T.translation() = t[v], T.linear() = q[v].normalized().toRotationMatrix();
    }
    graph.setEstimate(graph.vertices()[v].id, T);
  }
  return result;
}

}  // namespace tslam::graph
