#include "tslam/graph/robust_kernel.hpp"

#include <cmath>
#include <stdexcept>

namespace tslam::graph {

double RobustKernel::rho(double s) const {
  const double w2 = width * width;
  switch (type) {
    case KernelType::kNone: return s;
    case KernelType::kHuber: return s <= w2 ? s : 2.0 * width * std::sqrt(s) - w2;
    case KernelType::kCauchy: return w2 * std::log1p(s / w2);
    case KernelType::kDcs:  // integral of the DCS weight (2 Phi / (Phi + s))^2, continuous at s = Phi
      return s <= width ? s : width * (3.0 * s - width) / (width + s);
    case KernelType::kOff: return 0.0;
  }
  return s;
}

double RobustKernel::weight(double s) const {
  const double w2 = width * width;
  switch (type) {
    case KernelType::kNone: return 1.0;
    case KernelType::kHuber: return s <= w2 ? 1.0 : width / std::sqrt(s);
    case KernelType::kCauchy: return 1.0 / (1.0 + s / w2);
    case KernelType::kDcs: {
      if (s <= width) return 1.0;
      const double scale = 2.0 * width / (width + s);
      return scale * scale;
    }
    case KernelType::kOff: return 0.0;
  }
  return 1.0;
}

KernelType kernelTypeFromName(std::string_view name) {
  if (name == "none") return KernelType::kNone;
  if (name == "huber") return KernelType::kHuber;
  if (name == "cauchy") return KernelType::kCauchy;
  if (name == "dcs") return KernelType::kDcs;
  if (name == "off") return KernelType::kOff;
  throw std::invalid_argument("unknown robust kernel '" + std::string(name) + "' (none, huber, cauchy, dcs, off)");
}

std::string kernelTypeName(KernelType type) {
  switch (type) {
    case KernelType::kNone: return "none";
    case KernelType::kHuber: return "huber";
    case KernelType::kCauchy: return "cauchy";
    case KernelType::kDcs: return "dcs";
    case KernelType::kOff: return "off";
  }
  return "none";
}

}  // namespace tslam::graph
