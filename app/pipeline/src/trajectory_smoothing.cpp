#include "tslam/app/trajectory_smoothing.hpp"

#include <Eigen/SparseCholesky>
#include <stdexcept>
#include <vector>

namespace tslam::app {

namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

// The spline's two band matrices for knots t (n >= 3): Q (n x n-2), second
// differences scaled by the knot spacing, and R (n-2 x n-2), the integral of
// the squared second derivative in terms of the second derivatives at the
// inner knots. The fit is y - weight Q gamma with (R + weight Q^T Q) gamma = Q^T y.
void bandMatrices(const std::vector<double>& t, Eigen::SparseMatrix<double>& Q, Eigen::SparseMatrix<double>& R) {
  const auto n = static_cast<Eigen::Index>(t.size());
  Triplets q, r;
  for (Eigen::Index j = 1; j + 1 < n; ++j) {
    const double h_before = t[static_cast<std::size_t>(j)] - t[static_cast<std::size_t>(j - 1)];
    const double h_after = t[static_cast<std::size_t>(j + 1)] - t[static_cast<std::size_t>(j)];
    const Eigen::Index col = j - 1;
    q.emplace_back(j - 1, col, 1.0 / h_before);
    q.emplace_back(j, col, -1.0 / h_before - 1.0 / h_after);
    q.emplace_back(j + 1, col, 1.0 / h_after);
    r.emplace_back(col, col, (h_before + h_after) / 3.0);
    if (j + 2 < n) {
      r.emplace_back(col, col + 1, h_after / 6.0);
      r.emplace_back(col + 1, col, h_after / 6.0);
    }
  }
  Q.resize(n, n - 2);
  Q.setFromTriplets(q.begin(), q.end());
  R.resize(n - 2, n - 2);
  R.setFromTriplets(r.begin(), r.end());
}

}  // namespace

eval::Trajectory smoothPositions(const eval::Trajectory& trajectory, double weight) {
  if (weight < 0) throw std::invalid_argument("smoothing weight must not be negative");
  if (weight == 0 || trajectory.size() < 3) return trajectory;
  std::vector<double> t;
  t.reserve(trajectory.size());
  for (const auto& pose : trajectory) {
    const double seconds = hal::toSeconds(pose.stamp);
    if (!t.empty() && seconds <= t.back())
      throw std::invalid_argument("trajectory stamps must increase strictly to be smoothed");
    t.push_back(seconds);
  }
  Eigen::SparseMatrix<double> Q, R;
  bandMatrices(t, Q, R);
  const Eigen::SparseMatrix<double> A = R + weight * Eigen::SparseMatrix<double>(Q.transpose() * Q);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success) throw std::runtime_error("smoothing spline: band matrix not positive definite");

  const auto n = static_cast<Eigen::Index>(trajectory.size());
  Eigen::MatrixXd y(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) y.row(i) = trajectory[static_cast<std::size_t>(i)].T_world_robot.translation();
  const Eigen::MatrixXd gamma = solver.solve(Q.transpose() * y);
  const Eigen::MatrixXd fitted = y - weight * (Q * gamma);

  eval::Trajectory smoothed = trajectory;
  for (Eigen::Index i = 0; i < n; ++i)
    smoothed[static_cast<std::size_t>(i)].T_world_robot.translation() = fitted.row(i);
  return smoothed;
}

}  // namespace tslam::app
