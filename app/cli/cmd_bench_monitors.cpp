// tunnelslam bench monitors: the robot's reason to exist, end to end. Over N
// simulated seeds: a survey of a whole (small) ring with faulty monitors of
// every kind -> the export's radiation map -> the monitor verdicts with the
// GGO, EKF and SMS placements, scored against the simulator's truth
// (exports::DetectionTable). Not part of the test suite: each seed is a
// survey of ~13 simulated minutes.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/export/detection_table.hpp"
#include "tslam/app/export/export_run.hpp"
#include "tslam/app/export/run_folder.hpp"
#include "tslam/app/survey.hpp"

namespace tslam::app::cli {

namespace {

namespace fs = std::filesystem;

struct MonitorBenchOptions {
  int seeds = 3;
  std::uint64_t first_seed = 1;
  bool json = false;
  std::string config_file;
  double circumference_m = 1200.0;
  double monitor_spacing_m = 100.0;
  double false_alarm_rate = 0.01;
  bool camera = false;
  std::string keep_dir;
};

// The bench's world: one lap of a small ring (its doors anchoring the graph)
// whose monitors stand on activated stretches, five of them faulty, one of
// each kind; the LIDAR is the cloud source and, unless --camera, the camera
// (only visual odometry's input here) is off: it is most of a survey's cost.
Config benchConfig(const MonitorBenchOptions& o, std::uint64_t seed) {
  Config c = o.config_file.empty() ? Config{} : loadConfig(o.config_file);
  c.sim.world = "ring";
  c.sim.seed = seed;
  c.sim.ring.circumference_m = o.circumference_m;
  c.sim.ring.monitor_spacing_m = o.monitor_spacing_m;
  c.sim.ring.monitor_fault_kinds = "dead,stuck,drifting,miscalibrated,misplaced";
  c.sim.ring.faulty_monitors = 5;
  c.sim.radiation.monitor_hot_spots = true;
  // Point sources as dense along the tunnel as on the default ring.
  const hal::sim::SimConfig defaults;
  c.sim.radiation.source_count = static_cast<int>(
      std::lround(defaults.radiation.source_count * o.circumference_m / defaults.ring.circumference_m));
  c.sim.camera.enabled = o.camera;
  c.pipeline.cloud_source = "lidar";
  // One lap past the start by 40 m (the monitors behind the start), stops included.
  const double lap_s = (o.circumference_m + 40.0) / c.sim.trajectory.speed_m_s;
  const double stops_s = c.sim.trajectory.stop_interval_s > 0
                             ? lap_s / c.sim.trajectory.stop_interval_s * (c.sim.trajectory.stop_duration_s + 8.0)
                             : 0.0;
  c.sim.duration_s = lap_s + stops_s + 10.0;
  return c;
}

struct SeedResult {
  double survey_s = 0.0, export_s = 0.0, ggo_rms_m = 0.0, ekf_rms_m = 0.0, sms_rms_m = 0.0;
  std::size_t monitors = 0;
};

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

SeedResult runSeed(const MonitorBenchOptions& o, std::uint64_t seed, const fs::path& dir,
                   exports::DetectionTable& table) {
  SeedResult r;
  const Config config = benchConfig(o, seed);
  SurveyOptions survey;
  survey.out_dir = dir;
  auto start = std::chrono::steady_clock::now();
  const SurveySummary summary = runSimulatedSurvey(config, survey);
  r.survey_s = secondsSince(start);
  if (summary.error) {
    r.ggo_rms_m = summary.error->at("ggo").rms_m;
    r.ekf_rms_m = summary.error->at("ekf").rms_m;
    r.sms_rms_m = summary.error->at("sms").rms_m;
  }
  start = std::chrono::steady_clock::now();
  exports::ExportOptions options;
  options.verdicts_only = true;
  options.criterion.false_alarm_rate = o.false_alarm_rate;
  const exports::ExportResult result = exports::exportRun(dir, options);
  r.export_s = secondsSince(start);
  const fs::path truth_file = dir / "sim" / "monitors_truth.csv";
  const auto truth = exports::readMonitorTruth(truth_file);
  table.add(exports::Placement::ggo, result.verdicts, truth, truth_file.string());
  table.add(exports::Placement::ekf, result.verdicts_ekf, truth, truth_file.string());
  table.add(exports::Placement::sms, result.verdicts_sms, truth, truth_file.string());
  r.monitors = result.verdicts.size();
  return r;
}

void runBench(const MonitorBenchOptions& o) {
  const bool keep = !o.keep_dir.empty();
  const fs::path root = keep ? fs::path(o.keep_dir)
                             : fs::temp_directory_path() / ("tunnelslam-bench-monitors-" + std::to_string(::getpid()));
  exports::DetectionTable table;
  std::size_t monitors = 0;
  double cpu_s = 0.0;
  for (int i = 0; i < o.seeds; ++i) {
    const std::uint64_t seed = o.first_seed + static_cast<std::uint64_t>(i);
    const fs::path dir = root / ("seed-" + std::to_string(seed));
    fs::remove_all(dir);
    const SeedResult r = runSeed(o, seed, dir, table);
    monitors += r.monitors;
    cpu_s += r.survey_s + r.export_s;
    std::cerr << std::fixed << std::setprecision(1) << "bench monitors: seed " << seed << ": " << r.monitors
              << " monitors, survey " << r.survey_s << " s, export " << r.export_s << " s; keyframe rms GGO "
              << std::setprecision(2) << r.ggo_rms_m << " m, EKF " << r.ekf_rms_m << " m, SMS " << r.sms_rms_m
              << " m\n";
    if (!keep) fs::remove_all(dir);
    if (i + 1 < o.seeds) std::cerr << "bench monitors: after " << i + 1 << " seeds\n" << table.text();
  }
  if (!keep) fs::remove_all(root);
  if (o.json) {
    std::cout << table.json() << "\n";
    return;
  }
  std::cout << "bench monitors: " << o.seeds << " seeds from " << o.first_seed << ", ring " << o.circumference_m
            << " m, " << monitors << " monitors judged, false-alarm rate set to " << o.false_alarm_rate << ", "
            << std::fixed << std::setprecision(0) << cpu_s << " s\n"
            << table.text();
}

}  // namespace

void addBenchMonitorsCommand(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "monitors",
      "survey -> export -> monitor verdicts over simulated seeds with faulty monitors of every kind (dead, stuck, "
      "drifting, mis-calibrated, misplaced): detection and false-alarm rates per placement (GGO, EKF, SMS)");
  auto opt = std::make_shared<MonitorBenchOptions>();
  cmd->add_option("--seeds", opt->seeds, "how many simulated surveys")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--first-seed", opt->first_seed, "seed of the first survey")->capture_default_str();
  cmd->add_flag("--json", opt->json, "print {placement: {fault kind: {detection_rate, false_alarm_rate, ...}}}");
  cmd->add_option("--config", opt->config_file, "YAML configuration to start from (the bench sets its sim world)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--circumference", opt->circumference_m, "metres of the ring surveyed once per seed")
      ->check(CLI::Range(300.0, 7000.0))
      ->capture_default_str();
  cmd->add_option("--monitor-spacing", opt->monitor_spacing_m, "mean spacing of the fixed monitors (m)")
      ->check(CLI::Range(30.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--false-alarm-rate", opt->false_alarm_rate,
                  "the operator's false-alarm rate per healthy monitor (sets the verdicts' threshold)")
      ->check(CLI::Range(1e-9, 0.5))
      ->capture_default_str();
  cmd->add_flag("--camera", opt->camera, "simulate the camera too (visual odometry; several times the cost)");
  cmd->add_option("--keep", opt->keep_dir, "keep each seed's run folder under DIR (default: a temporary folder)")
      ->type_name("DIR");
  cmd->callback([opt] {
    try {
      runBench(*opt);
    } catch (const exports::ExportError& e) {
      throw CommandFailure(std::string("bench monitors: ") + e.what());
    } catch (const ConfigError& e) {
      throw CommandFailure(std::string("bench monitors: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(std::string("bench monitors: ") + e.what());
    }
  });
}

}  // namespace tslam::app::cli
