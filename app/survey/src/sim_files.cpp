#include "tslam/app/sim_files.hpp"

#include <fstream>
#include <iomanip>
#include <stdexcept>

#include "tslam/app/site.hpp"

namespace tslam::app {

namespace {

namespace fs = std::filesystem;
namespace sim = tslam::hal::sim;

std::ofstream openOut(const fs::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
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
  // The table is the site's: where it lists each monitor (wrong for a misplaced one).
  out << "id,x,y,z,chainage_m,reading_uSv_h\n";
  faults << "id,faulty,fault_kind,true_dose_uSv_h,true_chainage_m\n";
  for (const sim::Monitor& m : w.monitors()) {
    const Eigen::Vector3d& p = m.listed_position_world;
    out << m.id << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << m.listed_chainage_m << ',' << m.reading_uSv_h
        << '\n';
    faults << m.id << ',' << (m.faulty() ? 1 : 0) << ',' << sim::toString(m.fault) << ',' << m.true_dose_uSv_h << ','
           << m.chainage_m << '\n';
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

}  // namespace

void writeSimulatorFiles(const sim::Simulator& simulator, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  writeGroundTruth(simulator, dir / "groundtruth.tum");
  writeLandmarks(simulator.world(), dir / "landmarks.yaml");
  writeMonitors(simulator.world(), dir / "monitors.csv", dir / "monitors_truth.csv");
  writeWorld(simulator, dir / "world.yaml");
  writeSite(dir / "site.yaml", simulatorSite(simulator));
}

}  // namespace tslam::app
