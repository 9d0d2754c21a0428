#pragma once
// Sensor-to-robot calibration from a laser-tracker model: 3D points measured
// in the tracker's frame, labelled by the feature they lie on. Each body
// (robot, sensor) is defined by the same four features:
//   <body>_plane   >= 4 points on a reference face; its normal is the body's z
//   <body>_circle  >= 5 points on a circle parallel to that face (a bore, a
//                  ring, the housing's rim); its centre, projected onto the
//                  face and moved by origin_offset_m along z, is the origin
//   <body>_x_mark  >= 1 point; +x points from the origin towards it (in the face)
//   <body>_z_mark  optional, >= 1 point on the +z side of the face; without it
//                  z points up in the tracker frame (a levelled tracker)
// with <body> = robot | sensor. Then T_robot_sensor = T_tracker_robot^-1 *
// T_tracker_sensor. See docs/calibration.md.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "tslam/estimation/calibration/hand_eye.hpp"

namespace tslam::estimation::calibration {

struct LabelledPoint {
  std::string label;
  Eigen::Vector3d p_tracker = Eigen::Vector3d::Zero();
  std::size_t line = 0;  // where it came from, for error messages (0: unknown)
};

struct TrackerBodyConfig {
  // origin = circle centre on the reference face + origin_offset_m * z
  // (e.g. -0.30 for a top plate 30 cm above the robot's floor origin).
  double origin_offset_m = 0.0;
  double circle_radius_m = 0.0;  // expected circle radius from the drawing (0: not checked)
};

struct TrackerModelConfig {
  TrackerBodyConfig robot;
  TrackerBodyConfig sensor;
  // A feature fitting worse than this is reported as mislabelled/bad points.
  double max_fit_rms_m = 0.001;
  double max_radius_error_m = 0.002;  // |fitted - expected radius|
  double max_axis_angle_deg = 2.0;    // circle plane vs reference face
  double min_mark_distance_m = 0.01;  // marks this close to the origin/face give no direction
};

struct PlaneFit {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, sign arbitrary
  double rms_m = 0.0;
  double max_m = 0.0;
  std::size_t worst = 0;  // index of the farthest point
};

struct CircleFit {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double radius_m = 0.0;
  double rms_m = 0.0;  // 3D distance to the circle
  double max_m = 0.0;
  std::size_t worst = 0;
};

// Total least squares plane (SVD of the centred points); >= 3 points.
PlaneFit fitPlane(const std::vector<Eigen::Vector3d>& points);
// Plane, then the circle in it (algebraic fit refined geometrically); >= 3 points.
CircleFit fitCircle(const std::vector<Eigen::Vector3d>& points);

struct FeatureReport {
  std::string label;
  std::size_t points = 0;
  double rms_m = 0.0;
  double max_m = 0.0;
  double radius_m = 0.0;  // circles only
};

struct TrackerModelResult {
  Eigen::Isometry3d T_tracker_robot = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_tracker_sensor = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_robot_sensor = Eigen::Isometry3d::Identity();
  std::vector<FeatureReport> features;
};

// Throws CalibrationError naming the label (and the worst point's line) for
// an unknown label, a missing or too small feature, a fit worse than
// max_fit_rms_m (mislabelled points), or a mark that gives no direction.
TrackerModelResult calibrateFromTrackerModel(const std::vector<LabelledPoint>& points,
                                             const TrackerModelConfig& config);

}  // namespace tslam::estimation::calibration
