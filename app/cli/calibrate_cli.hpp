#pragma once
// What `calibrate` and `bench calibration` share (cmd_calibrate.cpp).
#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <string>

#include "tslam/app/config.hpp"
#include "tslam/app/sensor_motion.hpp"
#include "tslam/estimation/calibration/hand_eye.hpp"

namespace tslam::app::cli {

// The configuration file, or the built-in defaults without one.
Config loadOrDefault(const std::string& path);
// "xyz ... m, rpy ... deg" of a pose, for the reports.
std::string describePose(const Eigen::Isometry3d& T);
// --kernel's names: none | cauchy | huber (the default).
estimation::calibration::RobustKernel kernelNamed(const std::string& name);
// --normals-k and --min-planarity.
void addMatchingOptions(CLI::App& cmd, CalibrationMatching& m);

}  // namespace tslam::app::cli
