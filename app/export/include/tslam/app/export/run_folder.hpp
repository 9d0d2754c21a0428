#pragma once
// A finished run's folder as the exports read it (the layout `tunnelslam
// run` writes, docs/pipeline.md): keyframes with their marginal position
// covariances, the three stages' trajectories, the probe's readings, the
// fixed monitors and, for simulated runs, the simulator's truth.
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tslam/app/evaluation.hpp"

namespace tslam::app::exports {

// A missing or malformed input; the message names the file (and line, column).
class ExportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One row of keyframes.csv.
struct KeyframeRow {
  std::int64_t id = 0;
  double t_s = 0.0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();           // optimised (GGO)
  Eigen::Matrix3d covariance_world = Eigen::Matrix3d::Zero();  // marginal position covariance, m^2
  Eigen::Vector3d p_world_ekf = Eigen::Vector3d::Zero();
  std::string door_id;  // anchored here, or empty
};

// One row of radiation_readings.csv: `t` is the end of the counting interval.
struct ReadingRow {
  double t_s = 0.0;
  std::uint32_t counts = 0;
  double interval_s = 0.0;
  double dose_uSv_h = 0.0;
  std::size_t line = 0;  // in its file, for error messages
};

// One fixed monitor of the input table: an id, where it is (a world position,
// a chainage or both) and what it reports.
struct MonitorRow {
  std::string id;
  std::optional<Eigen::Vector3d> p_world;
  std::optional<double> chainage_m;
  double reading_uSv_h = 0.0;
  std::size_t line = 0;
};

// The simulator's truth about a monitor (sim/monitors_truth.csv).
struct MonitorTruth {
  std::string id;
  bool faulty = false;
  std::string fault;  // none | stuck | offset | dead
};

// keyframes.csv: header id,t,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,ekf_x,ekf_y,ekf_z,door_id.
std::vector<KeyframeRow> readKeyframes(const std::filesystem::path& path);
// radiation_readings.csv: header t,counts,interval_s,dose_rate_uSv_h.
std::vector<ReadingRow> readReadings(const std::filesystem::path& path);
// Monitor table: columns id and reading_uSv_h, and x,y,z or chainage_m (or
// both); other columns are ignored.
std::vector<MonitorRow> readMonitors(const std::filesystem::path& path);
// sim/monitors_truth.csv: id, faulty (0/1), optionally fault_kind (as `tunnelslam sim` writes it).
std::vector<MonitorTruth> readMonitorTruth(const std::filesystem::path& path);

void writeKeyframes(const std::filesystem::path& path, const std::vector<KeyframeRow>& rows);
void writeReadings(const std::filesystem::path& path, const std::vector<ReadingRow>& rows);
void writeMonitors(const std::filesystem::path& path, const std::vector<MonitorRow>& rows);
void writeMonitorTruth(const std::filesystem::path& path, const std::vector<MonitorTruth>& rows);

}  // namespace tslam::app::exports
