#include "export_test_util.hpp"

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "test_support.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/export/run_folder.hpp"
#include "tslam/registration/cloud_io.hpp"

namespace tslam::test::exporting {

namespace ex = tslam::app::exports;
namespace ev = tslam::app::eval;

namespace {

constexpr double kSensitivityCps = 100.0;  // counts per second per uSv/h
constexpr double kLaneY = -0.3;

Eigen::Isometry3d poseAtX(double x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, kLaneY, 0.0);
  return T;
}

// Two walls (y = +-2 m) and a floor strip around the robot, robot frame.
registration::PointCloud wallCloud() {
  registration::PointCloud cloud;
  for (double x = -3; x <= 3; x += 0.25)
    for (double z = 0.2; z <= 2.4; z += 0.25)
      for (double y : {2.0 - kLaneY, -2.0 - kLaneY}) {
        cloud.positions.emplace_back(float(x), float(y), float(z));
        cloud.intensities.push_back(float(40 + 10 * z));
      }
  return cloud;
}

}  // namespace

double syntheticDose(double x_m) {
  const Eigen::Vector3d source(50.0, 1.5, 0.7), p(x_m, kLaneY, 0.0);
  return 0.05 + 20.0 / std::max((source - p).squaredNorm(), 0.25);
}

SyntheticRun writeSyntheticRun(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "keyframes");
  fs::create_directories(dir / "sim");
  SyntheticRun run;
  ev::Trajectory ggo, ekf, truth;
  std::vector<ex::KeyframeRow> keyframes;
  const registration::PointCloud cloud = wallCloud();
  for (int i = 0; i <= 100; ++i) {
    const double x = i, t = 0.1 + x / run.speed_m_s;
    ex::KeyframeRow k;
    k.id = i;
    k.t_s = t;
    k.p_world = poseAtX(x).translation();
    k.covariance_world = Eigen::Vector3d(0.01 + 0.001 * i, 0.004, 0.01).asDiagonal();
    k.p_world_ekf = poseAtX(1.02 * x).translation();
    if (i == 30) k.door_id = "door-01";
    keyframes.push_back(k);
    ggo.push_back({hal::timeFromSeconds(t), poseAtX(x)});
    ekf.push_back({hal::timeFromSeconds(t), poseAtX(1.02 * x)});
    char name[32];
    std::snprintf(name, sizeof name, "kf_%06d.ply", i);
    registration::writeCloud(dir / "keyframes" / name, cloud, registration::CloudFormat::PlyBinary);
  }
  for (double t = 0.0; t <= ggo.back().stamp.time_since_epoch().count() * 1e-9 + 1.0; t += 0.05)
    truth.push_back({hal::timeFromSeconds(t), poseAtX(std::max(0.0, (t - 0.1) * run.speed_m_s))});
  run.keyframes = static_cast<int>(keyframes.size());
  ex::writeKeyframes(dir / "keyframes.csv", keyframes);
  ev::writeTumTrajectory(dir / "trajectory_ggo.tum", ggo);
  ev::writeTumTrajectory(dir / "trajectory_sms.tum", ggo);
  ev::writeTumTrajectory(dir / "trajectory_ekf.tum", ekf);
  ev::writeTumTrajectory(dir / "sim" / "groundtruth.tum", truth);

  std::mt19937 rng(7);
  std::vector<ex::ReadingRow> readings;
  const double end_s = keyframes.back().t_s;
  for (double t = 1.0; t <= end_s; t += 1.0) {
    const double x = (t - 0.5 - 0.1) * run.speed_m_s;
    const auto counts = std::poisson_distribution<int>(syntheticDose(x) * kSensitivityCps)(rng);
    readings.push_back({t, static_cast<std::uint32_t>(counts), 1.0, counts / kSensitivityCps});
  }
  run.readings = static_cast<int>(readings.size());
  ex::writeReadings(dir / "radiation_readings.csv", readings);

  auto monitor = [](const std::string& id, double x, double reading) {
    ex::MonitorRow m;
    m.id = id;
    m.p_world = Eigen::Vector3d(x, -1.85, 0.62);
    m.chainage_m = x;
    m.reading_uSv_h = reading;
    return m;
  };
  ex::writeMonitors(dir / "sim" / "monitors.csv",
                    {monitor("mon-001", 15.0, 1.02 * syntheticDose(15.0)), monitor("mon-002", 90.0, 0.0),
                     monitor("mon-003", 300.0, syntheticDose(300.0))});
  ex::writeMonitorTruth(dir / "sim" / "monitors_truth.csv",
                        {{"mon-001", false, "none"}, {"mon-002", true, "dead"}, {"mon-003", false, "none"}});
  writeFile(dir / "summary.json",
            R"({"source": "synthetic corridor", "duration_s": 67.0, "distance_m": 100.0, "keyframes": 101,
                "edges": 100, "loop_closures": 0, "doors_anchored": 1, "processing_s": 3.5,
                "realtime_factor": 19.1, "peak_rss_mib": 80.0, "stopped_early": false,
                "doors": {"missed": 0, "rejected": 0}})");
  return run;
}

std::string Csv::at(std::size_t row, const std::string& column) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == column) return rows.at(row).at(i);
  throw std::out_of_range("no column " + column);
}

Csv readCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  Csv csv;
  std::string line;
  for (bool first = true; std::getline(in, line); first = false) {
    std::vector<std::string> fields;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    (first ? csv.header : csv.rows.emplace_back()) = fields;
  }
  return csv;
}

bool wellFormedXml(const std::string& text, std::string& problem) {
  std::vector<std::string> open;
  std::size_t i = 0;
  while ((i = text.find('<', i)) != std::string::npos) {
    const std::size_t end = text.find('>', i);
    if (end == std::string::npos) return problem = "unterminated tag at " + std::to_string(i), false;
    const std::string tag = text.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.empty()) return problem = "empty tag", false;
    if (tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return problem = "unbalanced </" + tag.substr(1) + ">", false;
      open.pop_back();
      continue;
    }
    const std::string name = tag.substr(0, tag.find_first_of(" \t\n/"));
    std::size_t quotes = 0;
    for (char c : tag) quotes += c == '"';
    if (quotes % 2 != 0) return problem = "unquoted attribute in <" + name + ">", false;
    if (tag.back() != '/') open.push_back(name);
  }
  for (std::size_t k = 0; (k = text.find('&', k)) != std::string::npos; ++k) {
    const std::size_t semicolon = text.find(';', k);
    const std::string entity = text.substr(k, semicolon - k + 1);
    if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;")
      return problem = "bad entity " + entity.substr(0, 10), false;
  }
  if (!open.empty()) return problem = "unclosed <" + open.back() + ">", false;
  return true;
}

}  // namespace tslam::test::exporting
