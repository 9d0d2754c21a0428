// tunnelslam register SOURCE TARGET: registers two cloud files with the
// configured preprocessing and prints T_target_source and its quality.
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/registration/cloud_io.hpp"

namespace tslam::app::cli {

namespace {

namespace r = tslam::registration;

struct RegisterOptions {
  std::string source, target, init, method, config;
  double voxel_m = -1.0;  // < 0: as configured
  int threads = 0;        // 0: as configured
  bool json = false;
};

// A 4x4 row-major matrix in a text file (KITTI style; further text ignored).
Eigen::Isometry3d readInitialGuess(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandFailure(path + ": cannot open the initial guess");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i)
    if (!(in >> m(i / 4, i % 4)))
      throw CommandFailure(path + ": expected 16 numbers (a 4x4 row-major matrix), found " + std::to_string(i));
  if (!m.allFinite() || (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-6)
    throw CommandFailure(path + ": not a rigid transform (last row must be 0 0 0 1)");
  return Eigen::Isometry3d(m);
}

r::RegistrationConfig configure(const RegisterOptions& o) {
  r::RegistrationConfig c = o.config.empty() ? Config{}.registration : loadConfig(o.config).registration;
  if (!o.method.empty()) c.method = o.method;
  if (o.voxel_m >= 0.0) c.sampling.voxel_m = o.voxel_m;
  if (o.threads > 0) c.icp.threads = c.normals.threads = o.threads;
  return c;
}

r::PreparedCloud prepare(const std::string& path, const r::RegistrationConfig& c, std::size_t& dropped) {
  try {
    auto file = r::readCloud(path);
    dropped += file.dropped_non_finite;
    return r::PreparedCloud::build(file.cloud, c.sampling, c.normals);
  } catch (const r::CloudFileError& e) {
    throw CommandFailure(e.what());
  }
}

nlohmann::json toJson(const r::RegistrationResult& result, const std::string& method, double preprocess_ms,
                      std::size_t dropped) {
  nlohmann::json T = nlohmann::json::array();
  for (int i = 0; i < 4; ++i)
    T.push_back({result.T_target_source.matrix()(i, 0), result.T_target_source.matrix()(i, 1),
                 result.T_target_source.matrix()(i, 2), result.T_target_source.matrix()(i, 3)});
  nlohmann::json degenerate = nlohmann::json::array();
  for (const auto& d : result.degenerate_directions) degenerate.push_back(std::vector<double>(d.data(), d.data() + 6));
  return {{"method", method},
          {"T_target_source", T},
          {"converged", result.converged},
          {"iterations", result.iterations},
          {"fitness", result.fitness},
          {"rmse", result.rmse_m},
          {"inliers", result.inliers},
          {"eigenvalues", std::vector<double>(result.eigenvalues.data(), result.eigenvalues.data() + 6)},
          {"degenerate_directions", degenerate},
          {"dropped_non_finite", dropped},
          {"preprocess_ms", preprocess_ms},
          {"register_ms", result.register_ms},
          {"failure", result.failure}};
}

void printText(const r::RegistrationResult& result, double preprocess_ms) {
  std::cout << std::setprecision(9);
  for (int i = 0; i < 4; ++i)
    std::cout << result.T_target_source.matrix()(i, 0) << " " << result.T_target_source.matrix()(i, 1) << " "
              << result.T_target_source.matrix()(i, 2) << " " << result.T_target_source.matrix()(i, 3) << "\n";
  std::cout << std::setprecision(6) << "# converged " << (result.converged ? "yes" : "no") << ", iterations "
            << result.iterations << ", fitness " << result.fitness << ", rmse " << result.rmse_m << " m\n";
  std::cout << "# degenerate directions " << result.degenerate_directions.size();
  for (const auto& d : result.degenerate_directions) std::cout << " [" << d.transpose() << "]";
  std::cout << "\n# preprocess " << preprocess_ms << " ms, register " << result.register_ms << " ms\n";
}

void run(const RegisterOptions& o) {
  const r::RegistrationConfig config = configure(o);
  std::unique_ptr<r::Registration> method;
  try {
    method = r::makeRegistration(config);
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(e.what(), kUsage);
  }
  const Eigen::Isometry3d guess = o.init.empty() ? Eigen::Isometry3d::Identity() : readInitialGuess(o.init);
  std::size_t dropped = 0;
  const auto start = std::chrono::steady_clock::now();
  const r::PreparedCloud source = prepare(o.source, config, dropped);
  const r::PreparedCloud target = prepare(o.target, config, dropped);
  const double preprocess_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const r::RegistrationResult result = method->align(source, target, guess);
  if (o.json)
    std::cout << toJson(result, method->name(), preprocess_ms, dropped).dump(2) << "\n";
  else
    printText(result, preprocess_ms);
  if (!result.ok()) throw CommandFailure("registration failed: " + result.failure);
}

}  // namespace

void addRegisterCommand(CLI::App& app) {
  auto options = std::make_shared<RegisterOptions>();
  auto* cmd = app.add_subcommand("register", "register SOURCE onto TARGET and print T_target_source with its quality");
  cmd->add_option("SOURCE", options->source, "source cloud (PLY, PCD or KITTI .bin)")->required();
  cmd->add_option("TARGET", options->target, "target cloud (PLY, PCD or KITTI .bin)")->required();
  cmd->add_option("--init", options->init, "initial guess: a 4x4 row-major matrix file (default identity)")
      ->type_name("FILE");
  cmd->add_option("--method", options->method, "registration method (default: the configured one)")
      ->check(CLI::IsMember({"icp"}));
  cmd->add_option("--voxel", options->voxel_m, "voxel size in metres (overrides registration.sampling.voxel_m)")
      ->check(kNonNegative)
      ->type_name("M");
  cmd->add_option("--threads", options->threads, "worker threads (the result does not depend on it)")
      ->check(kPositive)
      ->type_name("N");
  cmd->add_option("--config", options->config, "configuration file (its registration section)")->type_name("FILE");
  cmd->add_flag("--json", options->json, "print one JSON object instead of text");
  cmd->callback([options] { run(*options); });
}

}  // namespace tslam::app::cli
