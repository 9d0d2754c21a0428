#pragma once
// The one configuration of a tunnelslam run. Each stage owns its own plain
// struct with in-class defaults; this file gathers them and app/ maps them to
// the YAML file. Nothing below app/ ever sees YAML.
#include <filesystem>
#include <string>
#include <vector>

#include "tslam/app/config_schema.hpp"
#include "tslam/app/pipeline_config.hpp"
#include "tslam/app/service_config.hpp"
#include "tslam/estimation/odometry.hpp"
#include "tslam/graph/graph_config.hpp"
#include "tslam/hal/devices/backends.hpp"
#include "tslam/hal/log/log_config.hpp"
#include "tslam/hal/sim/sim_config.hpp"
#include "tslam/registration/registration_config.hpp"

namespace tslam::app {

// Which backend serves each device, by name ("sim" or a real driver), and the drivers' settings.
using BackendsConfig = hal::devices::BackendsConfig;

struct RunConfig {
  std::string out_dir = "tunnelslam-run";
  double duration_s = 0.0;  // 0: until the source ends
  std::uint64_t seed = 1;
};

// The registration module's generic defaults, tuned for what the survey
// robot sees (app/config/src/config_registration.cpp says why).
registration::RegistrationConfig surveyRegistrationDefaults();

struct Config {
  // The site file (docs/formats.md): station, doors, monitors. Empty: none
  // (a live or CARMEN run then anchors nothing; the simulator brings its own).
  std::string site;
  RunConfig run;
  BackendsConfig backends;
  PipelineConfig pipeline;
  hal::sim::SimConfig sim;
  estimation::EstimationConfig estimation;
  registration::RegistrationConfig registration = surveyRegistrationDefaults();  // config_registration.cpp
  graph::GraphConfig graph;                                                      // section added by config_graph.cpp
  hal::log::LogConfig log;                                                       // section added by config_log.cpp
  ServiceConfig service;                                                         // config_service.cpp
};

void describe(ConfigVisitor& v, hal::sim::SimConfig& config);               // app/config/src/config_sim.cpp
void describe(ConfigVisitor& v, estimation::EstimationConfig& config);      // app/config/src/config_estimation.cpp
void describe(ConfigVisitor& v, PipelineConfig& config);                    // app/config/src/config_pipeline.cpp
void describe(ConfigVisitor& v, registration::RegistrationConfig& config);  // app/config/src/config_registration.cpp
void describe(ConfigVisitor& v, graph::GraphConfig& config);                // app/config/src/config_graph.cpp
void describe(ConfigVisitor& v, hal::log::LogConfig& config);               // app/config/src/config_log.cpp
void describe(ConfigVisitor& v, BackendsConfig& config);                    // app/config/src/config_backends.cpp
void describe(ConfigVisitor& v, ServiceConfig& config);                     // app/config/src/config_service.cpp
void describe(ConfigVisitor& v, Config& config);

// Parses YAML text; `source` names it in error messages (usually the path).
// What the text sets is laid over `base`; the rest keeps base's values.
Config parseConfig(const std::string& yaml_text, const std::string& source, Config base = {});
Config loadConfig(const std::filesystem::path& path, Config base = {});
// The full default file, every option with its documentation; with a
// profile's settings laid over the built-in defaults when one is named.
std::string defaultConfigYaml(const std::string& profile = "");

// Configuration profiles: YAML files shipped in app/config/profiles/ (built
// into the binary), each a set of defaults for one kind of run laid over the
// built-in ones ("planar": a 2D scanner with wheel odometry, CARMEN logs;
// "demo": the survey `tunnelslam run` makes without --config).
std::vector<std::string> profileNames();
// `base` with the profile's settings over it; ConfigError naming the
// profiles there are on an unknown name.
Config withProfile(const std::string& name, Config base = {});
// Any config written back as YAML (same layout as the default file).
std::string toYaml(const Config& config);

}  // namespace tslam::app
