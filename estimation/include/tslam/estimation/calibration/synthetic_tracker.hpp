#pragma once
// A synthetic laser-tracker survey of a robot and its sensor with known
// poses, for the tests and `tunnelslam bench calibration --method tracker`:
// the points an engineer would measure (docs/calibration.md), with tracker
// noise, labelled as calibrateFromTrackerModel expects.
//
// The robot: a top plate 0.30 m above the floor origin, a 60 mm bore at its
// centre, a mark 0.2 m ahead. The sensor (a VLP-16, 51.65 mm housing
// radius): its base face, the rim 20 mm above it, a mark on +x, a z mark on
// the top 72 mm above the base.
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "tslam/estimation/calibration/tracker_model.hpp"

namespace tslam::estimation::calibration {

struct SyntheticTrackerSurvey {
  Eigen::Isometry3d T_tracker_robot = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_robot_sensor = Eigen::Isometry3d::Identity();
  double noise_m = 5e-5;      // per coordinate: a laser tracker at a few metres
  bool sensor_z_mark = true;  // measure the sensor's z mark
  unsigned seed = 1;

  // The configuration matching the geometry above.
  TrackerModelConfig config() const {
    TrackerModelConfig c;
    c.robot.origin_offset_m = -0.30;
    c.robot.circle_radius_m = 0.03;
    c.sensor.circle_radius_m = 0.05165;
    return c;
  }

  // Point k has line k + 2 (line 1 is a CSV header).
  std::vector<LabelledPoint> measure() const {
    std::mt19937 rng(seed);
    std::vector<LabelledPoint> points;
    const Body robot{"robot", 0.2, 0.30, 0.03, 0.30, 0.2, 0.0};
    const Body sensor{"sensor", 0.05, 0.0, 0.05165, 0.02, 0.06, sensor_z_mark ? 0.072 : 0.0};
    add(points, rng, robot, T_tracker_robot);
    add(points, rng, sensor, T_tracker_robot * T_robot_sensor);
    return points;
  }

 private:
  struct Body {
    std::string name;
    double face_half_m, face_z, radius, rim_z, mark_x, z_mark;  // z_mark 0: not measured
  };

  void add(std::vector<LabelledPoint>& out, std::mt19937& rng, const Body& b, const Eigen::Isometry3d& T) const {
    std::normal_distribution<double> g(0.0, noise_m);
    auto point = [&](const std::string& feature, const Eigen::Vector3d& p_body) {
      out.push_back({b.name + feature, T * p_body + Eigen::Vector3d(g(rng), g(rng), g(rng)), out.size() + 2});
    };
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j)
        if (i * i + j * j > 1)  // around the centre, where the face is free
          point("_plane", {b.face_half_m * i / 2.0, b.face_half_m * j / 2.0, b.face_z});
    for (int k = 0; k < 12; ++k) {
      const double a = 2 * std::numbers::pi * k / 12.0;
      point("_circle", {b.radius * std::cos(a), b.radius * std::sin(a), b.rim_z});
    }
    for (int k = 0; k < 3; ++k) point("_x_mark", {b.mark_x, 0.0, b.face_z});
    if (b.z_mark != 0.0) point("_z_mark", {0.0, 0.0, b.z_mark});
  }
};

}  // namespace tslam::estimation::calibration
