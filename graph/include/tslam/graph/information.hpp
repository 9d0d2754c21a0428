#pragma once
// Information matrices that are not positive semi-definite: real graph files
// carry them (covariances inverted in single precision, hand-edited
// weights). A Gauss-Newton step with an indefinite weight is not a descent
// direction, so the solver must not see one; what to do instead is the
// caller's choice of policy.
#include <string>

#include "tslam/graph/pose_graph.hpp"

namespace tslam::graph {

enum class InformationPolicy {
  kReject,      // refuse the graph (the reader names the line)
  kNearestPsd,  // the nearest PSD matrix in the Frobenius norm (Higham 1988): negative eigenvalues set to 0
  kIsotropic,   // nearest PSD, then each block (translation, rotation) replaced by its mean eigenvalue times I
};

// "reject" | "nearest-psd" | "isotropic"; throws std::invalid_argument otherwise.
InformationPolicy informationPolicyFromName(const std::string& name);
std::string informationPolicyName(InformationPolicy policy);

// Why the top-left dof x dof block is not a usable information matrix
// ("has non-finite entries", "is not symmetric", "is not positive
// semi-definite"), or empty if it is. Round-off tolerance: 1e-9 relative
// to the largest entry, so a direction without information (eigenvalue 0)
// is accepted.
std::string informationDefect(const Matrix6d& information, int dof);

// The policy's replacement of an information matrix that is symmetric and
// finite but not PSD (kReject: returned unchanged). The result passes
// informationDefect().
Matrix6d repairedInformation(const Matrix6d& information, int dof, InformationPolicy policy);

}  // namespace tslam::graph
