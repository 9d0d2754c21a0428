// tunnelslam sim: generate a simulated world and survey, write its ground
// truth (trajectory, known landmarks, fixed monitors and their faults, the
// world description), optionally run every sensor stream.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app::cli {

namespace {

namespace fs = std::filesystem;
namespace sim = tslam::hal::sim;

std::ofstream openOut(const fs::path& path) {
  std::ofstream out(path);
  if (!out) throw CommandFailure("sim: cannot write " + path.string());
  out << std::setprecision(10);
  return out;
}

void writeGroundTruth(const sim::Simulator& s, const fs::path& path) {
  std::ofstream out = openOut(path);
  out << "# timestamp tx ty tz qx qy qz qw (T_world_robot, TUM format)\n";
  const double dt = 1.0 / s.config().trajectory.groundtruth_rate_hz;
  const double end = hal::toSeconds(s.endTime());
  for (std::int64_t i = 0; i * dt <= end + 1e-9; ++i) {
    const double t = static_cast<double>(i) * dt;
    const Eigen::Isometry3d T = s.T_world_robot(hal::timeFromSeconds(t));
    const Eigen::Quaterniond q(T.linear());
    const Eigen::Vector3d p = T.translation();
    out << std::fixed << std::setprecision(6) << t << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' '
        << std::setprecision(9) << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
}

void writePose(std::ostream& out, const Eigen::Isometry3d& T, const char* indent) {
  const Eigen::Vector3d p = T.translation();
  const Eigen::Quaterniond q(T.linear());
  out << indent << "position: [" << p.x() << ", " << p.y() << ", " << p.z() << "]\n"
      << indent << "orientation_xyzw: [" << q.x() << ", " << q.y() << ", " << q.z() << ", " << q.w() << "]\n";
}

void writeLandmarks(const sim::World& w, const fs::path& path) {
  std::ofstream out = openOut(path);
  out << "# Known landmarks: section doors. T_world_door: origin on the floor at the opening's centre,\n"
         "# x along the tunnel (increasing chainage), z up.\nlandmarks:\n";
  for (const sim::Door& d : w.doors()) {
    out << "  - id: " << d.id << "\n    kind: section_door\n    chainage_m: " << d.chainage_m << "\n";
    writePose(out, d.T_world_door, "    ");
    out << "    opening_width_m: " << d.opening_width_m << "\n    opening_height_m: " << d.opening_height_m
        << "\n    wall_thickness_m: " << d.wall_thickness_m << "\n";
  }
  if (w.doors().empty()) out << "  []\n";
}

void writeMonitors(const sim::World& w, const fs::path& table, const fs::path& truth) {
  std::ofstream out = openOut(table), faults = openOut(truth);
  out << "id,x,y,z,chainage_m,reading_uSv_h\n";
  faults << "id,faulty,fault_kind,true_dose_uSv_h\n";
  for (const sim::Monitor& m : w.monitors()) {
    const Eigen::Vector3d& p = m.position_world;
    out << m.id << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << m.chainage_m << ',' << m.reading_uSv_h
        << '\n';
    faults << m.id << ',' << (m.faulty() ? 1 : 0) << ',' << sim::toString(m.fault) << ',' << m.true_dose_uSv_h << '\n';
  }
}

void writeWorld(const sim::Simulator& s, const fs::path& path) {
  const sim::World& w = s.world();
  std::ofstream out = openOut(path);
  out << "world: " << s.config().world << "\nseed: " << s.config().seed
      << "\nreference_length_m: " << w.referenceLength()
      << "\nreference_closed: " << (w.referenceClosed() ? "true" : "false") << "\nprimitives: " << w.primitiveCount()
      << "\nstretches:\n";
  for (const sim::Stretch& st : w.stretches())
    out << "  - {kind: " << st.kind << ", begin_m: " << st.begin_m << ", end_m: " << st.end_m << "}\n";
  out << "radiation_sources:\n";
  for (const sim::RadiationSource& r : w.radiationSources())
    out << "  - {chainage_m: " << r.chainage_m << ", position: [" << r.position_world.x() << ", "
        << r.position_world.y() << ", " << r.position_world.z() << "], dose_uSv_h_at_1m: " << r.dose_uSv_h_at_1m
        << "}\n";
  out << "extrinsics:\n  T_robot_lidar:\n";
  writePose(out, s.T_robot_lidar(), "    ");
  out << "  T_robot_camera:\n";
  writePose(out, s.T_robot_camera(), "    ");
  out << "  T_robot_imu:\n";
  writePose(out, s.T_robot_imu(), "    ");
}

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
    std::string world, config_file, out = "sim-out";
    double duration = 0;
    std::uint64_t seed = 0;
    bool streams = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--world", o->world, "ring | room | city (default: the config's sim.world)")
      ->check(CLI::IsMember({"ring", "room", "city"}));
  cmd->add_option("--duration", o->duration, "seconds of survey (default: the config's sim.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "seed (default: the config's sim.seed)");
  cmd->add_option("--out", o->out, "output folder")->capture_default_str();
  cmd->add_option("--config", o->config_file, "YAML configuration file (its `sim` section)")->type_name("FILE");
  cmd->add_flag("--streams", o->streams, "also run every sensor stream and report counts and speed");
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
    std::error_code ec;
    fs::create_directories(o->out, ec);
    if (ec) throw CommandFailure("sim: cannot create " + o->out + ": " + ec.message());
    try {
      sim::Simulator s(config.sim);
      const fs::path out(o->out);
      writeGroundTruth(s, out / "groundtruth.tum");
      writeLandmarks(s.world(), out / "landmarks.yaml");
      writeMonitors(s.world(), out / "monitors.csv", out / "monitors_truth.csv");
      writeWorld(s, out / "world.yaml");
      std::cout << "sim: " << config.sim.world << " world, " << config.sim.duration_s << " s, seed " << config.sim.seed
                << ": wrote groundtruth.tum, landmarks.yaml, monitors.csv, monitors_truth.csv, world.yaml to " << o->out
                << "\n";
      if (o->streams) runStreams(s);
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(std::string("invalid simulator configuration: ") + e.what());
    }
  });
}

}  // namespace tslam::app::cli
