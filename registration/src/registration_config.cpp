#include "tslam/registration/registration_config.hpp"

#include <stdexcept>

namespace tslam::registration {

std::unique_ptr<Registration> makeRegistration(const RegistrationConfig& config) {
  if (config.method == "icp") return std::make_unique<IcpRegistration>(config.icp);
  throw std::invalid_argument("registration method '" + config.method + "' is unknown (known: icp)");
}

}  // namespace tslam::registration
