// tunnelslam run: the main job. With no arguments, a simulated survey of the
// ring tunnel with the built-in defaults; --config FILE runs what it configures.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/export/export_run.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"
#include "tslam/hal/devices/backends.hpp"

namespace tslam::app::cli {

namespace {

// The one piece of process-wide state: a signal handler can reach nothing else.
std::atomic<bool> g_stop_requested{false};

void onStopSignal(int) {
  if (g_stop_requested.exchange(true)) _exit(130);  // a second signal: exit at once
}

void printProgress(double fraction) {
  constexpr int kWidth = 40;
  const int filled = static_cast<int>(fraction * kWidth);
  std::cerr << "\r[" << std::string(static_cast<std::size_t>(filled), '#')
            << std::string(static_cast<std::size_t>(kWidth - filled), ' ') << "] " << static_cast<int>(fraction * 100)
            << "%" << (fraction >= 1.0 ? "\n" : "") << std::flush;
}

struct RunArgs {
  std::string config_file;
  std::string out_dir;
  std::string world;
  std::string replay;
  std::string carmen;
  double duration_s = -1;
  bool quiet = false;
  bool no_export = false;
};

Config configFor(const RunArgs& args) {
  Config config;
  // The built-in default survey: about 1.3 km of the ring with its doors, a
  // LIDAR survey (the camera's rendering would triple the simulation time).
  config.sim.duration_s = 900.0;
  config.sim.camera.enabled = false;
  if (!args.config_file.empty()) {
    try {
      config = loadConfig(args.config_file);
    } catch (const ConfigError& e) {
      throw CommandFailure(std::string("invalid configuration:\n") + e.what());
    }
  }
  if (!args.world.empty()) config.sim.world = args.world;
  if (args.duration_s >= 0) config.sim.duration_s = args.duration_s;
  if (!args.out_dir.empty()) config.run.out_dir = args.out_dir;
  return config;
}

// The run's outputs are already on disk: an export failure is reported
// (exit 1) but loses nothing; `tunnelslam export --run DIR` can redo it.
void exportResults(const std::filesystem::path& run_dir) {
  try {
    std::cout << exports::formatExportResult(exports::exportRun(run_dir)) << "report in " << run_dir.string()
              << "/report.html\n";
  } catch (const exports::ExportError& e) {
    throw CommandFailure(std::string("export after the run: ") + e.what() + " (the run's outputs are kept in " +
                         run_dir.string() + ")");
  }
}

// On the robot: the live devices the backends section names. A stop request
// (Ctrl-C, SIGTERM) ends reading; what is queued is still processed.
SurveySummary runLiveSurvey(const Config& config, const SurveyOptions& options) {
  std::unique_ptr<hal::devices::DeviceSource> source;
  try {
    source = hal::devices::makeDeviceSource(config.backends);
  } catch (const std::exception& e) {
    throw CommandFailure(std::string("backends: ") + e.what());
  }
  std::jthread stop_watch([&source](std::stop_token token) {
    while (!token.stop_requested() && !g_stop_requested.load())
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (g_stop_requested.load()) source->finish();
  });
  SurveyInput input;
  input.name = "live";
  input.source = source.get();
  input.expected_duration_s = config.run.duration_s;
  SurveyOptions live = options;
  live.stop = nullptr;  // the source ends itself after finish(), so queued data is not lost
  return runSurvey(config, input, live);
}

SurveySummary runConfiguredSurvey(const Config& config, const RunArgs& args, const SurveyOptions& options) {
  if (!args.replay.empty()) return runReplaySurvey(config, args.replay, options);
  if (!args.carmen.empty()) {
    try {
      return runCarmenSurvey(config, args.carmen, options);
    } catch (const hal::carmen::CarmenLogError& e) {
      throw CommandFailure(std::string("CARMEN log: ") + e.what());
    }
  }
  if (hal::devices::usesDevices(config.backends)) return runLiveSurvey(config, options);
  return runSimulatedSurvey(config, options);
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand(
      "run", "run the SLAM pipeline; with no arguments a simulated LIDAR survey of ~1.3 km of the ring tunnel");
  cmd->add_option("--config", args->config_file, "configuration file (see `tunnelslam config --print-defaults`)")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out_dir, "output folder (default: run.out_dir, ./tunnelslam-run)")->type_name("DIR");
  cmd->add_option("--world", args->world, "simulated world, overrides sim.world")
      ->check(CLI::IsMember({"ring", "room", "city"}));
  cmd->add_option("--duration", args->duration_s, "seconds of simulated survey, overrides sim.duration_s")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--replay", args->replay, "run on a field log (the replay backend) instead of the simulator")
      ->type_name("FILE.mcap")
      ->check(CLI::ExistingFile);
  cmd->add_option("--carmen", args->carmen, "run on a CARMEN laser log (.clf or .clf.bz2): odometry + front laser")
      ->type_name("LOG")
      ->check(CLI::ExistingFile)
      ->excludes("--replay");
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->add_flag("--no-export", args->no_export,
                "skip `tunnelslam export` (radiation map, plots, report.html) at the end");
  cmd->callback([args] {
    Config config = configFor(*args);
    std::signal(SIGINT, onStopSignal);
    std::signal(SIGTERM, onStopSignal);
    SurveyOptions options;
    options.out_dir = config.run.out_dir;
    options.stop = &g_stop_requested;
    if (!args->quiet && isatty(STDERR_FILENO)) options.progress = printProgress;
    const auto recorder = startRunLog(config, args->replay, options);  // log.enabled: records through options.tap
    const SurveySummary summary = runConfiguredSurvey(config, *args, options);
    std::cout << formatSummary(summary);
    if (recorder) {
      recorder->close();
      std::cout << formatRecorderStats(recorder->stats());
    }
    if (!args->no_export) exportResults(options.out_dir);
    std::cout << "outputs in " << options.out_dir.string() << "/\n";
  });
}

}  // namespace tslam::app::cli
