#pragma once
// The simulator's own files, the ground truth a run is judged against:
// groundtruth.tum, landmarks.yaml (the known doors), monitors.csv (the fixed
// monitors as the operator gets them), monitors_truth.csv (which are faulty),
// world.yaml and site.yaml (the world as a site file: what a live run is
// given with --site). `tunnelslam sim` writes them; a simulated run keeps
// them under <run>/sim/.
#include <filesystem>

#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app {

// Writes the six files into dir (created). Throws std::runtime_error naming
// the file that cannot be written.
void writeSimulatorFiles(const hal::sim::Simulator& simulator, const std::filesystem::path& dir);

}  // namespace tslam::app
