#include "tslam/registration/registration_config.hpp"

#include <stdexcept>

namespace tslam::registration {

std::unique_ptr<Registration> makeRegistration(const RegistrationConfig& config) {
  if (config.method == "icp") return std::make_unique<IcpRegistration>(config.icp);
  if (config.method == "feature") return std::make_unique<FeatureRegistration>(config.features, config.icp);
  throw std::invalid_argument("registration method '" + config.method + "' is unknown (known: icp, feature)");
}

}  // namespace tslam::registration
