#pragma once
// Robust kernels on an edge's squared Mahalanobis error s = e^T Omega e.
// The solver minimises sum rho(s) by iteratively reweighted least squares:
// each edge's normal-equation contribution is scaled by rho'(s).
#include <string>
#include <string_view>

namespace tslam::graph {

enum class KernelType {
  kNone,    // plain least squares: rho(s) = s
  kHuber,   // quadratic up to |e| = width, linear beyond
  kCauchy,  // rho(s) = width^2 log(1 + s / width^2)
  kDcs,     // dynamic covariance scaling (Agarwal et al. 2013), width = Phi:
            // the closed form of switchable constraints, for false loop closures
  kOff,     // rho(s) = 0: a switchable constraint whose switch is held at 0 (a
            // loop closure the pairwise-consistency check refused; the edge is
            // kept, so the graph file still shows it)
};

struct RobustKernel {
  KernelType type = KernelType::kNone;
  // Huber/Cauchy: the error norm (in sigmas) where the kernel departs from
  // the quadratic. DCS: Phi, in units of chi2.
  double width = 1.0;

  // rho(s) and its derivative rho'(s), the IRLS weight, for s >= 0.
  double rho(double s) const;
  double weight(double s) const;
};

// "none", "huber", "cauchy", "dcs", "off"; throws std::invalid_argument on others.
KernelType kernelTypeFromName(std::string_view name);
std::string kernelTypeName(KernelType type);

}  // namespace tslam::graph
