// The site file: its schema declared once (describe() over the file's
// structs, read and printed by the configuration's visitors), then the
// checks a schema cannot say (required fields, unique ids), with lines.
#include "tslam/app/site.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "tslam/app/config_schema.hpp"
#include "tslam/hal/sim/sim_config.hpp"

namespace tslam::app {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// The file's own shape: a pose as position and roll/pitch/yaw (Z-Y-X,
// degrees), as the sensor mounts of the configuration.
struct PoseEntry {
  std::vector<double> xyz_m{0.0, 0.0, 0.0};
  std::vector<double> rpy_deg{0.0, 0.0, 0.0};
};
struct DoorEntry {
  std::string id;
  PoseEntry pose;
  double wall_thickness_m = 0.0;
  double sigma_position_m = 0.0;
  double sigma_heading_deg = 0.0;
};
struct MonitorEntry {
  std::string id;
  std::vector<double> xyz_m{0.0, 0.0, 0.0};
  double reading_uSv_h = 0.0;
};
struct SiteFile {
  std::string frame;
  PoseEntry station;
  std::vector<DoorEntry> doors;
  std::vector<MonitorEntry> monitors;
};

void describe(ConfigVisitor& v, PoseEntry& p) {
  v.field("xyz_m", p.xyz_m, 3, "position in the site frame (metres)");
  v.field("rpy_deg", p.rpy_deg, 3, "roll, pitch, yaw (Z-Y-X, degrees) of the object's frame in the site frame");
}

void describe(ConfigVisitor& v, DoorEntry& d) {
  v.field("id", d.id, "the door's name, as painted on it (unique)");
  describe(v, d.pose);
  v.field("wall_thickness_m", d.wall_thickness_m, "thickness of the door's wall (the frame sits in its mid-plane)",
          Range::positive());
  v.field("sigma_position_m", d.sigma_position_m, "standard deviation of the surveyed position", Range::atLeast(0));
  v.field("sigma_heading_deg", d.sigma_heading_deg, "standard deviation of the surveyed heading", Range::atLeast(0));
}

void describe(ConfigVisitor& v, MonitorEntry& m) {
  v.field("id", m.id, "the monitor's name (unique)");
  v.field("xyz_m", m.xyz_m, 3, "its position in the site frame (metres)");
  v.field("reading_uSv_h", m.reading_uSv_h, "what it reported over the survey (uSv/h)", Range::atLeast(0));
}

void describe(ConfigVisitor& v, SiteFile& s) {
  v.field("frame", s.frame, "name of the frame every pose is in (the tunnel's survey frame)");
  v.section("station", "the charging station: the robot's pose where the survey starts (x forward, z up)",
            [&] { describe(v, s.station); });
  listOf(v, "doors", "section doors: x through the opening towards increasing chainage, origin on the floor", s.doors,
         [](ConfigVisitor& vv, DoorEntry& d) { describe(vv, d); });
  listOf(v, "monitors", "fixed radiation monitors", s.monitors,
         [](ConfigVisitor& vv, MonitorEntry& m) { describe(vv, m); });
}

Eigen::Isometry3d poseOf(const PoseEntry& p) { return hal::sim::toIsometry({p.xyz_m, p.rpy_deg}); }

PoseEntry entryOf(const Eigen::Isometry3d& T) {
  // R = Rz(yaw) Ry(pitch) Rx(roll), yaw and roll in (-180, 180]: what an
  // operator reads (Eigen's eulerAngles puts yaw in [0, 180]).
  const Eigen::Matrix3d& R = T.linear();
  const Eigen::Vector3d p = T.translation();
  return {{p.x(), p.y(), p.z()},
          {std::atan2(R(2, 1), R(2, 2)) * kRadToDeg, std::asin(std::clamp(-R(2, 0), -1.0, 1.0)) * kRadToDeg,
           std::atan2(R(1, 0), R(0, 0)) * kRadToDeg}};
}

// What the schema cannot say: the fields without a sensible default must be
// there, and ids are unique, each problem with the line of its item.
class SiteChecks {
 public:
  explicit SiteChecks(std::string source) : source_(std::move(source)) {}

  std::vector<std::string> check(const YAML::Node& root) {
    required(root, "", "frame");
    required(root, "", "station");
    items(root, "doors", {"id", "xyz_m", "wall_thickness_m"});
    items(root, "monitors", {"id", "xyz_m", "reading_uSv_h"});
    return problems_;
  }

 private:
  void items(const YAML::Node& root, const std::string& list, const std::vector<std::string>& fields) {
    const YAML::Node n = root[list];
    if (!n || !n.IsSequence()) return;
    std::map<std::string, std::size_t> first_line;
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsMap()) continue;  // the schema has said so
      const std::string where = list + "[" + std::to_string(i) + "]";
      for (const auto& f : fields) required(n[i], where, f);
      const YAML::Node id = n[i]["id"];
      if (!id || !id.IsScalar()) continue;
      const auto [it, inserted] = first_line.emplace(id.Scalar(), line(id));
      if (!inserted)
        problems_.push_back(source_ + ":" + std::to_string(line(id)) + ": key '" + where + ".id': '" + id.Scalar() +
                            "' is already the id of line " + std::to_string(it->second));
    }
  }

  void required(const YAML::Node& parent, const std::string& where, const std::string& key) {
    const YAML::Node n = parent[key];
    const bool empty_string = n && n.IsScalar() && n.Scalar().empty();
    if (n && !n.IsNull() && !empty_string) return;
    problems_.push_back(source_ + ":" + std::to_string(n ? line(n) : line(parent)) + ": key '" +
                        (where.empty() ? key : where + "." + key) + "': required, missing");
  }

  static std::size_t line(const YAML::Node& n) { return static_cast<std::size_t>(std::max(0, n.Mark().line)) + 1; }

  std::string source_;
  std::vector<std::string> problems_;
};

SiteInfo siteOf(const SiteFile& file) {
  SiteInfo site;
  site.frame = file.frame;
  site.T_world_start = poseOf(file.station);
  for (const DoorEntry& d : file.doors)
    site.doors.push_back({d.id, poseOf(d.pose), d.wall_thickness_m, d.sigma_position_m, d.sigma_heading_deg});
  for (const MonitorEntry& m : file.monitors)
    site.monitors.push_back({m.id, Eigen::Vector3d(m.xyz_m[0], m.xyz_m[1], m.xyz_m[2]), m.reading_uSv_h});
  return site;
}

SiteFile fileOf(const SiteInfo& site) {
  SiteFile file;
  file.frame = site.frame;
  file.station = entryOf(site.T_world_start);
  for (const KnownDoor& d : site.doors)
    file.doors.push_back({d.id, entryOf(d.T_world_door), d.wall_thickness_m, d.sigma_position_m, d.sigma_heading_deg});
  for (const SiteMonitor& m : site.monitors)
    file.monitors.push_back({m.id, {m.p_world.x(), m.p_world.y(), m.p_world.z()}, m.reading_uSv_h});
  return file;
}

bool samePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tolerance_m) {
  return (a.translation() - b.translation()).norm() <= tolerance_m && (a.linear() - b.linear()).norm() <= tolerance_m;
}

}  // namespace

SiteInfo parseSite(const std::string& yaml_text, const std::string& source) {
  SiteFile file;
  std::vector<std::string> problems;
  try {
    readYaml(yaml_text, source, [&file](ConfigVisitor& v) { describe(v, file); });
  } catch (const ConfigError& e) {
    problems = e.problems();
  }
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception&) {
    throw ConfigError(problems);  // readYaml has said where the text stops being YAML
  }
  if (root.IsMap())
    for (auto& p : SiteChecks(source).check(root)) problems.push_back(std::move(p));
  if (!problems.empty()) throw ConfigError(problems);
  return siteOf(file);
}

SiteInfo loadSite(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError({path.string() + ": cannot open the site file"});
  std::stringstream text;
  text << in.rdbuf();
  return parseSite(text.str(), path.string());
}

std::string siteYaml(const SiteInfo& site) {
  SiteFile file = fileOf(site);
  return "# tunnelslam site file (docs/formats.md)\n" +
         printYaml([&file](ConfigVisitor& v) { describe(v, file); }, false);
}

void writeSite(const std::filesystem::path& path, const SiteInfo& site) {
  std::ofstream out(path);
  out << siteYaml(site);
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

SiteInfo simulatorSite(const hal::sim::Simulator& simulator) {
  SiteInfo site;
  site.frame = "sim:" + simulator.config().world;
  site.T_world_start = simulator.T_world_robot(hal::Time{});
  for (const auto& d : simulator.world().doors())
    site.doors.push_back({d.id, d.T_world_door, d.wall_thickness_m, 0.0, 0.0});
  for (const auto& m : simulator.world().monitors()) site.monitors.push_back({m.id, m.position_world, m.reading_uSv_h});
  return site;
}

bool sameSite(const SiteInfo& a, const SiteInfo& b, double tolerance_m) {
  if (a.frame != b.frame || !samePose(a.T_world_start, b.T_world_start, tolerance_m) ||
      a.doors.size() != b.doors.size() || a.monitors.size() != b.monitors.size())
    return false;
  for (std::size_t i = 0; i < a.doors.size(); ++i) {
    const KnownDoor &x = a.doors[i], &y = b.doors[i];
    if (x.id != y.id || !samePose(x.T_world_door, y.T_world_door, tolerance_m) ||
        std::abs(x.wall_thickness_m - y.wall_thickness_m) > tolerance_m ||
        std::abs(x.sigma_position_m - y.sigma_position_m) > tolerance_m ||
        std::abs(x.sigma_heading_deg - y.sigma_heading_deg) > tolerance_m)
      return false;
  }
  for (std::size_t i = 0; i < a.monitors.size(); ++i) {
    const SiteMonitor &x = a.monitors[i], &y = b.monitors[i];
    if (x.id != y.id || (x.p_world - y.p_world).norm() > tolerance_m ||
        std::abs(x.reading_uSv_h - y.reading_uSv_h) > 1e-9)
      return false;
  }
  return true;
}

std::string describeSite(const SiteInfo& site) {
  return "frame '" + site.frame + "': " + std::to_string(site.doors.size()) +
         (site.doors.size() == 1 ? " door, " : " doors, ") + std::to_string(site.monitors.size()) +
         (site.monitors.size() == 1 ? " monitor" : " monitors");
}

}  // namespace tslam::app
