#pragma once
// The registration stage's configuration: how scans are sampled and prepared
// and which method aligns them. Mapped to YAML in app/src/config_registration.cpp.
#include <memory>
#include <string>

#include "tslam/registration/filters.hpp"
#include "tslam/registration/icp.hpp"
#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::registration {

struct RegistrationConfig {
  std::string method = "icp";  // "icp" (the feature-based method adds its own name)
  SamplingConfig sampling;
  NormalConfig normals;
  IcpConfig icp;
};

// The method named by config.method; throws std::invalid_argument for an
// unknown name.
std::unique_ptr<Registration> makeRegistration(const RegistrationConfig& config);

}  // namespace tslam::registration
