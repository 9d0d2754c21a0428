#pragma once
// The registration stage's configuration: how scans are sampled and prepared
// and which method aligns them. Mapped to YAML in app/config/src/config_registration.cpp.
#include <memory>
#include <string>

#include "tslam/registration/feature_registration.hpp"
#include "tslam/registration/filters.hpp"
#include "tslam/registration/icp.hpp"
#include "tslam/registration/prepared_cloud.hpp"

namespace tslam::registration {

struct RegistrationConfig {
  // "icp", or "feature": ISS + FPFH + RANSAC, then ICP (ignores the guess;
  // for when the guess is poor)
  std::string method = "icp";
  SamplingConfig sampling;
  NormalConfig normals;
  IcpConfig icp;
  FeatureConfig features;  // used by "feature" (its refinement uses `icp`)
};

// The method named by config.method; throws std::invalid_argument for an
// unknown name.
std::unique_ptr<Registration> makeRegistration(const RegistrationConfig& config);

}  // namespace tslam::registration
