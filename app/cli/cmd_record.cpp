// tunnelslam record: the configured backends' streams to a field log, no
// SLAM. The simulator's streams (every backend `sim`) for sim.duration_s;
// live devices until Ctrl-C / SIGTERM or --duration seconds, with the
// device health and the onboard service's status as `run` reports them.
#include <iostream>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/service.hpp"
#include "tslam/app/site.hpp"

namespace tslam::app::cli {

namespace {

namespace fs = std::filesystem;

struct RecordArgs {
  std::string config_file, out_dir = "tunnelslam-record", site;
  double duration_s = -1;
};

Config recordConfig(const RecordArgs& args) {
  Config config;
  if (!args.config_file.empty()) {
    try {
      config = loadConfig(args.config_file);
    } catch (const ConfigError& e) {
      throw CommandFailure(std::string("invalid configuration:\n") + e.what());
    }
  }
  if (!args.site.empty()) config.site = args.site;
  return config;
}

std::optional<SiteInfo> recordSite(const Config& config) {
  if (config.site.empty()) return std::nullopt;
  try {
    return loadSite(config.site);
  } catch (const ConfigError& e) {
    throw CommandFailure(std::string("invalid site file:\n") + e.what());
  }
}

std::string backendsLine(const BackendsConfig& b) {
  return "record: backends encoders=" + b.encoders + " imu=" + b.imu + " lidar=" + b.lidar + " camera=" + b.camera +
         " radiation=" + b.radiation;
}

// Each stream's health at the end: state, messages, garbage, and why when not ok.
std::string formatStreamHealth(const std::vector<hal::StreamHealth>& streams) {
  std::string out;
  for (const auto& s : streams) {
    out += "  health " + s.stream + " " + hal::toString(s.health.state) + ": " + std::to_string(s.health.messages) +
           " messages, " + std::to_string(s.health.garbage) + " garbage";
    out += (s.health.reason.empty() ? "" : " (" + s.health.reason + ")") + "\n";
  }
  return out;
}

void recordSimulator(Config config, const RecordArgs& args, const fs::path& path) {
  if (args.duration_s >= 0) config.sim.duration_s = args.duration_s;
  if (config.sim.lidar.output == "scans") config.sim.lidar.output = "packets";  // raw: lossless, decoded on replay
  try {
    hal::sim::Simulator simulator(config.sim);
    std::cout << backendsLine(config.backends) << ", " << config.sim.duration_s << " s\n";
    const auto site = config.site.empty() ? simulatorSite(simulator) : *recordSite(config);
    const auto stats = recordSource(simulator, path, config.log, site);
    std::cout << formatRecorderStats(stats);
    if (stats.stopped)
      throw CommandFailure("record: the field log is incomplete: " + stats.stop_reason, kLogIncomplete);
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(std::string("invalid simulator configuration: ") + e.what());
  }
}

// Live devices: every stream the backends name (a `sim` one is not
// recorded: the simulator cannot run beside the robot's clock).
void recordDevices(const Config& config, const RecordArgs& args, const fs::path& path) {
  const auto site = recordSite(config);
  std::unique_ptr<hal::devices::DeviceSource> source;
  try {
    source = hal::devices::makeDeviceSource(config.backends);
  } catch (const std::exception& e) {
    throw CommandFailure(std::string("backends: ") + e.what());
  }
  installStopSignals();
  auto onboard = service::OnboardService::fromEnvironment(config.service, std::cerr);
  std::ostringstream duration;
  duration << args.duration_s << " s";
  std::cout << backendsLine(config.backends) << ", " << (args.duration_s > 0 ? duration.str() : "until stopped")
            << (site ? ", site " + describeSite(*site) : std::string(", no site")) << "\n"
            << std::flush;
  onboard.started("recording");
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(args.duration_s));
  const std::jthread stop_watch([&](std::stop_token token) {
    while (!token.stop_requested() && !stopFlag().load() &&
           (args.duration_s <= 0 || std::chrono::steady_clock::now() < until))
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    onboard.stopping("stop requested: writing the field log");
    source->finish();  // what is queued is still recorded
  });
  const auto stats = recordSource(*source, path, config.log, site, [&] { onboard.heartbeat(source.get()); });
  std::cout << formatRecorderStats(stats) << formatStreamHealth(source->health());
  if (stats.stopped) throw CommandFailure("record: the field log is incomplete: " + stats.stop_reason, kLogIncomplete);
}

void runRecord(const RecordArgs& args) {
  const Config config = recordConfig(args);
  const fs::path path = hal::log::logFilePath(config.log, args.out_dir, hal::log::utcCompactNow());
  if (hal::devices::usesDevices(config.backends))
    recordDevices(config, args, path);
  else
    recordSimulator(config, args, path);
}

}  // namespace

void addRecordCommand(CLI::App& app) {
  auto args = std::make_shared<RecordArgs>();
  auto* cmd = app.add_subcommand("record",
                                 "record the configured backends' sensor streams to a field log (MCAP) without running "
                                 "SLAM: the simulator's, or live devices until Ctrl-C / SIGTERM");
  cmd->add_option("--config", args->config_file, "configuration file: its `backends`, `sim` and `log` sections")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out_dir, "folder of the log, unless log.folder is set")
      ->check(kOutputPath)
      ->type_name("DIR")
      ->capture_default_str();
  cmd->add_option("--site", args->site, "site file recorded in the log (docs/formats.md); overrides `site:`")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_option("--duration", args->duration_s,
                  "seconds: of simulated survey (overrides sim.duration_s), or of live recording (0: until stopped)")
      ->check(kNonNegative);
  cmd->callback([args] { runRecord(*args); });
}

}  // namespace tslam::app::cli
