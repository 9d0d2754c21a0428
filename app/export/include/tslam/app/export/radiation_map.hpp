#pragma once
// The radiation map: every probe reading placed where it was taken, on the
// optimised (GGO) trajectory interpolated at its time, with the position
// uncertainty from the graph's marginal covariances, its chainage, and the
// EKF-only and SMS-only (open-chain) placements beside it.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <vector>

#include "tslam/app/evaluation.hpp"
#include "tslam/app/export/run_folder.hpp"

namespace tslam::hal::sim {
class World;
}

namespace tslam::app::exports {

// Position along the tunnel's reference line: the simulated world's line
// (wrapped on a closed ring), or, with no world description, the distance
// travelled along a reference trajectory.
class ChainageModel {
 public:
  // The world's reference line (the world must outlive the model).
  static ChainageModel ofWorld(const hal::sim::World& world);
  // Arc length along the trajectory's positions, at the nearest segment.
  static ChainageModel alongTrajectory(const eval::Trajectory& trajectory);

  double chainage(const Eigen::Vector3d& p_world) const { return chainage_(p_world); }
  // Unit direction of increasing chainage at a point (horizontal).
  Eigen::Vector3d direction(const Eigen::Vector3d& p_world) const { return direction_(p_world); }
  // Length of a closed line (chainage wraps), or 0 for an open one.
  double closedLength() const noexcept { return closed_length_m_; }
  // |a - b| along the line, the short way round on a closed one.
  double separation(double a_m, double b_m) const;
  // How the model was made, for the report ("world reference line", ...).
  const std::string& description() const noexcept { return description_; }

 private:
  std::function<double(const Eigen::Vector3d&)> chainage_;
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> direction_;
  double closed_length_m_ = 0.0;
  std::string description_;
};

struct PlacementOptions {
  // The reading is placed at the middle of its counting interval, where the
  // probe was on average while it counted.
  bool at_interval_middle = true;
  // A reading up to this far (s) before the first / after the last keyframe
  // is held at the end pose; farther out is an input error.
  double span_tolerance_s = 2.0;
  // Between keyframes farther apart than this (s) readings are not placed
  // (a gap in the trajectory) and counted as unplaced.
  double max_keyframe_gap_s = 60.0;
};

struct PlacedReading {
  ReadingRow reading;
  double t_placed_s = 0.0;                                // the time its position is taken at
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();      // GGO
  Eigen::Vector3d p_world_ekf = Eigen::Vector3d::Zero();  // EKF only
  Eigen::Vector3d p_world_sms = Eigen::Vector3d::Zero();  // SMS only
  double sigma_m = 0.0;           // sqrt(trace) of the interpolated marginal position covariance
  double sigma_chainage_m = 0.0;  // its standard deviation along the reference line
  double chainage_m = 0.0;
  double chainage_ekf_m = 0.0;
  double chainage_sms_m = 0.0;
};

struct RadiationMap {
  std::vector<PlacedReading> readings;
  std::size_t unplaced = 0;  // in trajectory gaps
};

// The marginal position covariance at time t, linear between the keyframes
// either side (held at the ends). keyframes: increasing t.
Eigen::Matrix3d covarianceAt(const std::vector<KeyframeRow>& keyframes, double t_s);

// Places each reading; `readings_source` names the readings file in errors.
// Throws ExportError (file:line) for a reading outside the run's time span.
RadiationMap placeReadings(const std::vector<ReadingRow>& readings, const std::string& readings_source,
                           const eval::Trajectory& ggo, const eval::Trajectory& ekf, const eval::Trajectory& sms,
                           const std::vector<KeyframeRow>& keyframes, const ChainageModel& chainage,
                           const PlacementOptions& options = {});

// radiation.csv: t,x,y,z,chainage_m,dose_rate_uSv_h,counts,interval_s,sigma_m,sigma_chainage_m,
// ekf_x,ekf_y,ekf_z,ekf_chainage_m (t: the reading's own stamp).
void writeRadiationCsv(const std::filesystem::path& path, const RadiationMap& map);

}  // namespace tslam::app::exports
