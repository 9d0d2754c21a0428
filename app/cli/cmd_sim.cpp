// tunnelslam sim: generate a simulated world and survey, write its ground
// truth (trajectory, known landmarks, fixed monitors and their faults, the
// world description), optionally run every sensor stream.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/kitti_survey.hpp"
#include "tslam/app/sim_files.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app::cli {

namespace {

namespace fs = std::filesystem;
namespace sim = tslam::hal::sim;

void runStreams(sim::Simulator& s) {
  const auto start = std::chrono::steady_clock::now();
  std::map<std::string, std::uint64_t> counts;
  while (auto m = s.next()) ++counts[hal::streamName(*m)];
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const auto& [name, n] : counts) std::cout << "  " << name << ": " << n << " messages\n";
  std::cout << "simulated " << hal::toSeconds(s.endTime()) << " s in " << wall << " s wall ("
            << hal::toSeconds(s.endTime()) / wall << "x real time)\n";
}

}  // namespace

void addSimCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim", "simulate a world and survey; write its ground truth and world files");
  struct Options {
    std::string world, config_file, out = "sim-out", log, kitti_out;
    double duration = 0;
    std::uint64_t seed = 0;
    bool streams = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--world", o->world, "ring | room | city (default: the config's sim.world)")
      ->check(CLI::IsMember({"ring", "room", "city"}));
  cmd->add_option("--duration", o->duration, "seconds of survey (default: the config's sim.duration_s)")
      ->check(kPositive);
  cmd->add_option("--seed", o->seed, "seed (default: the config's sim.seed)");
  cmd->add_option("--out", o->out, "output folder")
      ->check(kOutputPath)->capture_default_str();
  cmd->add_option("--config", o->config_file, "YAML configuration file (its `sim` section)")->type_name("FILE");
  cmd->add_flag("--streams", o->streams, "also run every sensor stream and report counts and speed");
  cmd->add_option("--log", o->log, "record every sensor stream to this field log (LIDAR as raw packets; config `log`)")
      ->type_name("FILE.mcap");
  cmd->add_option("--kitti-out", o->kitti_out,
                  "also write the LIDAR survey as a KITTI odometry sequence (velodyne/, times.txt, calib.txt, "
                  "poses.txt) to this folder, for `run --kitti`")
      ->type_name("DIR");
  cmd->callback([o, cmd] {
    Config config;
    if (!o->config_file.empty()) {
      try {
        config = loadConfig(o->config_file);
      } catch (const ConfigError& e) {
        throw CommandFailure(std::string("invalid configuration:\n") + e.what());
      }
    }
    if (!o->world.empty()) config.sim.world = o->world;
    if (cmd->count("--duration") > 0) config.sim.duration_s = o->duration;
    if (cmd->count("--seed") > 0) config.sim.seed = o->seed;
    if (!o->log.empty() && config.sim.lidar.output == "scans") config.sim.lidar.output = "packets";
    std::error_code ec;
    fs::create_directories(o->out, ec);
    if (ec) throw CommandFailure("sim: cannot create " + o->out + ": " + ec.message());
    try {
      sim::Simulator s(config.sim);
      writeSimulatorFiles(s, o->out);
      std::cout
          << "sim: " << config.sim.world << " world, " << config.sim.duration_s << " s, seed " << config.sim.seed
          << ": wrote groundtruth.tum, landmarks.yaml, monitors.csv, monitors_truth.csv, world.yaml, site.yaml to "
          << o->out << "\n";
      if (!o->log.empty()) {
        const auto stats = recordSource(s, o->log, config.log, simulatorSite(s));
        std::cout << formatRecorderStats(stats);
        if (stats.stopped) throw CommandFailure("sim --log: the field log is incomplete: " + stats.stop_reason, kLogIncomplete);
      }
      if (o->streams && o->log.empty()) runStreams(s);
      if (!o->kitti_out.empty())
        std::cout << "sim: " << writeKittiSequence(config.sim, o->kitti_out) << " scans as a KITTI sequence in "
                  << o->kitti_out << "\n";
    } catch (const CommandFailure&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(std::string("invalid simulator configuration: ") + e.what());
    } catch (const std::runtime_error& e) {
      throw CommandFailure(std::string("sim: ") + e.what());
    }
  });
}

}  // namespace tslam::app::cli
