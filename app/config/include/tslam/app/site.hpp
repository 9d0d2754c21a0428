#pragma once
// The site: what the operator knows of the tunnel before the survey, one
// YAML file per tunnel (docs/formats.md, "Site file"): the frame, the
// charging station (the survey's start), the section doors (the graph's
// anchors) and the fixed radiation monitors (what the export judges). The
// simulator writes its world as such a file, so a simulated run and a live
// one read the same thing; a run's folder and its field log keep the site
// it used.
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "tslam/app/door_anchoring.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app {

struct SiteMonitor {
  std::string id;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double reading_uSv_h = 0.0;  // what the monitor reports: the robot's measurement is compared with it
};

struct SiteInfo {
  std::string frame;                                                // the name of the frame of every pose below
  Eigen::Isometry3d T_world_start = Eigen::Isometry3d::Identity();  // the charging station
  std::vector<KnownDoor> doors;
  std::vector<SiteMonitor> monitors;
};

// Parses a site file's text; `source` names it in errors. Throws
// ConfigError (config_schema.hpp) with every problem as `source:line: key
// 'doors[2].wall_thickness_m': what`: unknown keys, types, ranges, missing
// required fields, duplicate ids.
SiteInfo parseSite(const std::string& yaml_text, const std::string& source);
SiteInfo loadSite(const std::filesystem::path& path);
// The site as a site file (parseSite of it gives the site back to 1e-9).
std::string siteYaml(const SiteInfo& site);
// Writes siteYaml; throws std::runtime_error naming the file it cannot write.
void writeSite(const std::filesystem::path& path, const SiteInfo& site);

// The simulated world as a site: its frame "sim:<world>", the robot's start
// pose, its doors (exact: sigma 0) and its monitors with their readings.
SiteInfo simulatorSite(const hal::sim::Simulator& simulator);

// Same frame, start, doors and monitors (ids equal, poses within tolerance_m
// and tolerance_m per metre in rotation, readings within 1e-9).
bool sameSite(const SiteInfo& a, const SiteInfo& b, double tolerance_m = 1e-6);
// "frame 'sps-ring': 3 doors, 12 monitors".
std::string describeSite(const SiteInfo& site);

}  // namespace tslam::app
