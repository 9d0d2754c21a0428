// tunnelslam run: the main job. With no arguments, a simulated survey of the
// ring tunnel with the built-in defaults; --config FILE runs what it configures.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "tslam/app/bag_survey.hpp"
#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/export/export_run.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/kitti_survey.hpp"
#include "tslam/app/scan_sequence.hpp"
#include "tslam/app/resume.hpp"
#include "tslam/app/service.hpp"
#include "tslam/app/site.hpp"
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

}  // namespace

const std::atomic<bool>& stopFlag() noexcept { return g_stop_requested; }

void installStopSignals() {
  std::signal(SIGINT, onStopSignal);
  std::signal(SIGTERM, onStopSignal);
}

namespace {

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
  std::string site;
  CarmenReplayOptions carmen_replay;
  std::string bag;
  std::string kitti;
  std::string scans;
  std::vector<std::string> topics;  // KIND=NAME
  double duration_s = -1;
  bool quiet = false;
  bool no_export = false;
  bool self_test = false;
  bool resume = false;
  bool overwrite = false;
};

// Without --config: the demo profile's survey.
Config configFor(const RunArgs& args) {
  Config config = args.config_file.empty() ? withProfile("demo") : Config{};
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
  if (!args.site.empty()) config.site = args.site;
  return config;
}

// The site a field log (--replay) or a bag (--bag) recorded, if it did.
std::optional<SiteInfo> recordedSite(const std::string& option, const std::string& log) {
  try {
    return readSite(hal::log::McapReader(log));
  } catch (const std::exception& e) {
    throw CommandFailure(option + ": " + e.what());
  }
}

// The site the run uses, set in options: the operator's (--site, or the
// config's `site:`) wins, with a warning when a replayed log recorded
// another; else a replay's (or a bag's) recorded one; a simulated run brings its
// world's (runSimulatedSurvey); a live or CARMEN run without one has none.
void chooseSite(const Config& config, const RunArgs& args, SurveyOptions& options) {
  std::optional<SiteInfo> given;
  if (!config.site.empty()) {
    try {
      given = loadSite(config.site);
    } catch (const ConfigError& e) {
      throw CommandFailure(std::string("invalid site file:\n") + e.what());
    }
  }
  const std::string& log = args.replay.empty() ? args.bag : args.replay;
  const auto recorded = log.empty() ? std::nullopt : recordedSite(args.replay.empty() ? "--bag" : "--replay", log);
  if (given && recorded && !sameSite(*given, *recorded))
    std::cerr << "warning: the site " << config.site << " (" << describeSite(*given) << ") differs from the one " << log
              << " recorded (" << describeSite(*recorded) << "): anchoring to " << config.site << "\n";
  if (given) {
    options.site = given;
    options.site_source = config.site;
  } else if (recorded) {
    options.site = recorded;
    options.site_source = "recorded in " + log;
  }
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

std::unique_ptr<hal::devices::DeviceSource> openLiveDevices(const Config& config) {
  if (!hal::devices::usesDevices(config.backends)) return nullptr;
  try {
    return hal::devices::makeDeviceSource(config.backends);
  } catch (const std::exception& e) {
    throw CommandFailure(std::string("backends: ") + e.what());
  }
}

// On the robot: the live devices the backends section names, at the site's
// station and doors (options.site; none: nothing anchors). A stop request
// (Ctrl-C, SIGTERM) ends reading; what is queued is still processed, and the
// survey can go on with --resume.
SurveySummary runLiveSurvey(const Config& config, hal::devices::DeviceSource& source, const SurveyOptions& options) {
  SurveyInput input;
  input.name = "live";
  input.source = &source;
  input.expected_duration_s = config.run.duration_s;
  SurveyOptions live = options;
  live.drain_on_stop = true;  // the source ends itself after finish(), so queued data is not lost
  return runSurvey(config, input, live);
}

// --topic KIND=NAME, each KIND at most once.
hal::ros2::BagConfig bagTopics(const std::vector<std::string>& topics) {
  hal::ros2::BagConfig config;
  for (const std::string& t : topics) {
    const auto eq = t.find('=');
    const auto kind = hal::ros2::kindFromName(t.substr(0, eq));
    if (eq == std::string::npos || !kind || eq + 1 == t.size())
      throw CLI::ValidationError("--topic", "'" + t + "': expected KIND=NAME with KIND lidar, laser, imu or odometry");
    if (!config.topics.emplace(*kind, t.substr(eq + 1)).second)
      throw CLI::ValidationError("--topic", "'" + t + "': " + hal::ros2::kindName(*kind) + " given twice");
  }
  return config;
}

SurveySummary runBag(const Config& config, const RunArgs& args, const SurveyOptions& options) {
  BagRunOptions run;
  run.bag = bagTopics(args.topics);
  run.config_file = args.config_file;
  try {
    std::string layout;
    auto summary = runBagSurvey(config, args.bag, options, run, &layout);
    std::cout << "ROS 2 bag " << args.bag << ":\n" << layout;
    return summary;
  } catch (const hal::ros2::BagError& e) {
    throw CommandFailure(std::string("ROS 2 bag: ") + e.what());
  } catch (const hal::log::LogError& e) {
    throw CommandFailure(std::string("ROS 2 bag: ") + e.what());
  }
}

SurveySummary runKitti(const Config& config, const RunArgs& args, const SurveyOptions& options) {
  KittiRunOptions run;
  run.config_file = args.config_file;
  KittiOutputs outputs;
  try {
    auto summary = runKittiSurvey(config, args.kitti, options, run, &outputs);
    std::cout << "KITTI sequence " << args.kitti << ": poses in " << outputs.poses.string() << "\n";
    if (outputs.metric) std::cout << kitti::formatMetric(*outputs.metric);
    return summary;
  } catch (const SequenceError& e) {
    throw CommandFailure(std::string("KITTI sequence: ") + e.what());
  }
}

SurveySummary runScans(const Config& config, const RunArgs& args, const SurveyOptions& options) {
  try {
    auto summary = runScanFolderSurvey(config, args.scans, options, args.config_file);
    std::cout << "scans in " << args.scans << ": every scan's pose in "
              << (options.out_dir / "trajectory_scans.tum").string() << "\n";
    return summary;
  } catch (const SequenceError& e) {
    throw CommandFailure(std::string("scan folder: ") + e.what());
  }
}

SurveySummary runConfiguredSurvey(const Config& config, const RunArgs& args, hal::devices::DeviceSource* live,
                                  const SurveyOptions& options) {
  if (!args.replay.empty()) return runReplaySurvey(config, args.replay, options);
  if (!args.bag.empty()) return runBag(config, args, options);
  if (!args.kitti.empty()) return runKitti(config, args, options);
  if (!args.scans.empty()) return runScans(config, args, options);
  if (!args.carmen.empty()) {
    try {
      CarmenReplayOptions replay = args.carmen_replay;
      replay.config_file = args.config_file;
      return runCarmenSurvey(config, args.carmen, options, replay);
    } catch (const hal::carmen::CarmenLogError& e) {
      throw CommandFailure(std::string("CARMEN log: ") + e.what());
    }
  }
  if (live) return runLiveSurvey(config, *live, options);
  return runSimulatedSurvey(config, options);
}

// --resume: an interrupted survey in the output folder continues from its checkpoint.
std::optional<Checkpoint> resumeFrom(const std::filesystem::path& out_dir) {
  try {
    auto checkpoint = prepareResume(out_dir);
    if (checkpoint)
      std::cout << "resuming segment " << checkpoint->segment << " of " << out_dir.string() << " at t "
                << hal::toSeconds(checkpoint->stamp) << " s, from (" << checkpoint->T_world_robot.translation().x()
                << ", " << checkpoint->T_world_robot.translation().y() << ") m\n";
    return checkpoint;
  } catch (const std::exception& e) {
    throw CommandFailure(std::string("--resume: ") + e.what());
  }
}

// Waits for a stop request (or the end of the run): then STOPPING=1, and a
// live source stops reading (what is queued is still processed).
std::jthread watchStop(service::OnboardService& onboard, hal::devices::DeviceSource* live) {
  return std::jthread([&onboard, live](std::stop_token token) {
    while (!token.stop_requested() && !g_stop_requested.load())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!g_stop_requested.load()) return;
    onboard.stopping("stop requested: finishing the keyframe, optimising, writing the outputs");
    if (live) live->finish();
  });
}

// A second run into a folder would leave the first run's keyframe files
// beside its own: a non-empty folder is refused unless --overwrite (which
// empties it) or --resume (which continues what is there).
void prepareOutputFolder(const std::filesystem::path& out_dir, bool overwrite, bool resume) {
  namespace fs = std::filesystem;
  if (const std::string bad = controlCharacterIn(out_dir.string()); !bad.empty())
    throw CommandFailure("output folder '" + out_dir.string() + "' " + bad);
  std::error_code ec;
  if (!fs::exists(out_dir, ec)) return;
  if (!fs::is_directory(out_dir, ec)) throw CommandFailure(out_dir.string() + ": exists and is not a folder");
  if (resume || fs::is_empty(out_dir, ec)) return;
  if (!overwrite)
    throw CommandFailure(out_dir.string() +
                         ": the output folder is not empty (a previous run?): --overwrite replaces it, --resume "
                         "continues an interrupted survey in it");
  const fs::path canonical = fs::weakly_canonical(out_dir, ec);
  if (canonical == canonical.root_path() || canonical == fs::current_path(ec))
    throw CommandFailure(out_dir.string() + ": --overwrite will not empty the root or the current folder");
  for (const auto& entry : fs::directory_iterator(out_dir)) fs::remove_all(entry.path());
}

void runCommand(const RunArgs& args) {
  Config config = configFor(args);
  prepareOutputFolder(config.run.out_dir, args.overwrite, args.resume);
  installStopSignals();
  SurveyOptions options;
  options.out_dir = config.run.out_dir;
  options.stop = &g_stop_requested;
  if (!args.quiet && isatty(STDERR_FILENO)) options.progress = printProgress;
  if (args.resume) options.resume = resumeFrom(options.out_dir);

  auto onboard = service::OnboardService::fromEnvironment(config.service, std::cerr);
  const auto live =
      args.replay.empty() && args.carmen.empty() && args.bag.empty() && args.kitti.empty() && args.scans.empty()
          ? openLiveDevices(config)
          : nullptr;
  options.skip_to_checkpoint = live == nullptr;  // a log or the simulator starts again from its beginning
  if (args.self_test) {
    const auto report = onboard.selfTest(config, live.get(), std::cout);
    if (const auto* failure = report.firstFailure())
      throw CommandFailure("self-test failed: " + failure->name + ": " + failure->detail);
  }
  options.heartbeat = [&onboard, source = live.get()] { onboard.heartbeat(source); };
  chooseSite(config, args, options);
  const bool simulated = !live && args.replay.empty() && args.carmen.empty() && args.bag.empty() &&
                         args.kitti.empty() && args.scans.empty();
  std::optional<SiteInfo> logged_site = options.site;
  if (!logged_site && simulated && config.log.enabled) logged_site = simulatorSite(hal::sim::Simulator(config.sim));
  const auto recorder =
      startRunLog(config, simulated, logged_site, options);  // log.enabled: records through options.tap
  onboard.started(options.resume ? "surveying (resumed)" : "surveying");
  SurveySummary summary;
  {
    const std::jthread stop_watch = watchStop(onboard, live.get());
    summary = runConfiguredSurvey(config, args, live.get(), options);
  }
  onboard.stopping("writing the outputs");
  std::cout << formatSummary(summary);
  if (recorder) {
    recorder->close();
    std::cout << formatRecorderStats(recorder->stats());
  }
  if (!args.no_export) exportResults(options.out_dir);
  std::cout << "outputs in " << options.out_dir.string() << "/\n";
  if (g_stop_requested.load())
    throw CommandFailure("stopped by a signal: the outputs in " + options.out_dir.string() +
                             " are written and marked partial (summary.json: stopped_early)",
                         kInterrupted);
  if (recorder && recorder->stats().stopped)
    throw CommandFailure("the survey completed, but the field log is incomplete: " + recorder->stats().stop_reason,
                         kLogIncomplete);
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand(
      "run", "run the SLAM pipeline; with no arguments a simulated LIDAR survey of ~1.3 km of the ring tunnel");
  cmd->add_option("--config", args->config_file, "configuration file (see `tunnelslam config --print-defaults`)")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out_dir, "output folder (default: run.out_dir, ./tunnelslam-run)")
      ->check(kOutputPath)->type_name("DIR");
  cmd->add_option("--world", args->world, "simulated world, overrides sim.world")
      ->check(CLI::IsMember({"ring", "room", "city"}));
  cmd->add_option("--duration", args->duration_s, "seconds of simulated survey, overrides sim.duration_s")
      ->check(kNonNegative);
  cmd->add_option("--replay", args->replay, "run on a field log (the replay backend) instead of the simulator")
      ->type_name("FILE.mcap")
      ->check(CLI::ExistingFile);
  cmd->add_option("--carmen", args->carmen, "run on a CARMEN laser log (.clf or .clf.bz2): odometry + front laser")
      ->type_name("LOG")
      ->check(CLI::ExistingFile)
      ->excludes("--replay");
  cmd->add_option("--carmen-retime", args->carmen_replay.retime_window_lines,
                  "CARMEN: replay stamps are the mean of the logged stamps of this many lines on either side, "
                  "in file order (bursty loggers); 0 replays at the logged stamps")
      ->type_name("LINES")
      ->capture_default_str()
      ->needs("--carmen");
  auto* bag = cmd->add_option("--bag", args->bag,
                               "run on a ROS 2 bag in MCAP (CDR): PointCloud2 or LaserScan, Imu, Odometry, "
                               "/tf_static (docs/formats.md)")
                  ->type_name("FILE.mcap")
                  ->check(CLI::ExistingFile)
                  ->excludes("--replay")
                  ->excludes("--carmen");
  cmd->add_option("--kitti", args->kitti,
                  "run on a KITTI odometry sequence (velodyne/*.bin, times.txt, calib.txt; poses.txt scores it): "
                  "LIDAR only, scan-to-scan odometry with a constant-velocity guess")
      ->type_name("DIR")
      ->check(CLI::ExistingDirectory)
      ->excludes("--replay")
      ->excludes("--carmen")
      ->excludes(bag);
  cmd->add_option("--scans", args->scans,
                  "run on a folder of PLY/PCD/KITTI-bin scans in name order (times from times.txt or the file "
                  "names): LIDAR only, as --kitti")
      ->type_name("DIR")
      ->check(CLI::ExistingDirectory)
      ->excludes("--replay")
      ->excludes("--carmen")
      ->excludes("--kitti")
      ->excludes(bag);
  cmd->add_option("--topic", args->topics,
                  "ROS 2 bag: the topic of a kind where the bag has several (lidar, laser, imu, odometry, rgbd, colour, depth, "
                  "camera_info); "
                  "repeatable")
      ->type_name("KIND=NAME")
      ->needs(bag);
  cmd->add_option("--site", args->site,
                  "site file (station, doors, monitors; docs/formats.md), overrides the config's `site:`; "
                  "a replay's recorded site yields to it, with a warning when they differ")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->add_flag("--no-export", args->no_export,
                "skip `tunnelslam export` (radiation map, plots, report.html) at the end");
  cmd->add_flag("--self-test", args->self_test,
                "check the configuration, disk, clock and every configured device first; exit 1 if one fails");
  auto* resume = cmd->add_flag("--resume", args->resume,
                               "continue an interrupted survey in the output folder from its checkpoint (resume.json)");
  cmd->add_flag("--overwrite", args->overwrite,
                "empty a non-empty output folder first (without it, or --resume, a non-empty folder is refused)")
      ->excludes(resume);
  cmd->add_flag_callback(
      "--service",
      [args] {
        args->self_test = true;
        args->resume = true;
      },
      "the onboard service: --self-test --resume (systemd: READY, WATCHDOG, STOPPING; docs/deployment.md)");
  cmd->callback([args] { runCommand(*args); });
}

}  // namespace tslam::app::cli
