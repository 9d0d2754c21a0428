#include "tslam/graph/information.hpp"

#include <Eigen/Eigenvalues>
#include <stdexcept>

namespace tslam::graph {

namespace {

double tolerance(const Eigen::MatrixXd& block) { return 1e-9 * (1.0 + block.cwiseAbs().maxCoeff()); }

// Rows/columns of each isotropic block: (x, y, z | rotation) in SE(3),
// (x, y | theta) in SE(2).
Eigen::MatrixXd isotropicBlocks(const Eigen::MatrixXd& psd) {
  const int dof = static_cast<int>(psd.rows());
  const int translation = dof == 6 ? 3 : 2;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(dof, dof);
  const double tau = psd.topLeftCorner(translation, translation).trace() / translation;
  const int rotation = dof - translation;
  const double kappa = psd.bottomRightCorner(rotation, rotation).trace() / rotation;
  out.topLeftCorner(translation, translation).diagonal().setConstant(tau);
  out.bottomRightCorner(rotation, rotation).diagonal().setConstant(kappa);
  return out;
}

}  // namespace

InformationPolicy informationPolicyFromName(const std::string& name) {
  if (name == "reject") return InformationPolicy::kReject;
  if (name == "nearest-psd") return InformationPolicy::kNearestPsd;
  if (name == "isotropic") return InformationPolicy::kIsotropic;
  throw std::invalid_argument("unknown information policy '" + name + "' (reject, nearest-psd, isotropic)");
}

std::string informationPolicyName(InformationPolicy policy) {
  switch (policy) {
    case InformationPolicy::kReject: return "reject";
    case InformationPolicy::kNearestPsd: return "nearest-psd";
    case InformationPolicy::kIsotropic: return "isotropic";
  }
  return "unknown";
}

std::string informationDefect(const Matrix6d& information, int dof) {
  const Eigen::MatrixXd block = information.topLeftCorner(dof, dof);
  if (!block.allFinite()) return "has non-finite entries";
  if ((block - block.transpose()).cwiseAbs().maxCoeff() > tolerance(block)) return "is not symmetric";
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(block, Eigen::EigenvaluesOnly);
  if (eigen.info() != Eigen::Success || eigen.eigenvalues().minCoeff() < -tolerance(block))
    return "is not positive semi-definite";
  return {};
}

Matrix6d repairedInformation(const Matrix6d& information, int dof, InformationPolicy policy) {
  if (policy == InformationPolicy::kReject) return information;
  const Eigen::MatrixXd block = information.topLeftCorner(dof, dof);
  if (!block.allFinite()) throw std::invalid_argument("information matrix has non-finite entries: cannot repair");
  const Eigen::MatrixXd symmetric = 0.5 * (block + block.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(symmetric);
  const Eigen::MatrixXd& V = eigen.eigenvectors();
  Eigen::MatrixXd psd = V * eigen.eigenvalues().cwiseMax(0.0).asDiagonal() * V.transpose();
  psd = 0.5 * (psd + psd.transpose());  // exactly symmetric, as the g2o writer stores one triangle
  Matrix6d out = information;
  out.topLeftCorner(dof, dof) = policy == InformationPolicy::kIsotropic ? isotropicBlocks(psd) : psd;
  return out;
}

}  // namespace tslam::graph
