#pragma once
// Everything people look at after a survey, from a finished run's folder:
// radiation.csv, monitors.csv (verdicts), map.ply, the plots (PNG and SVG),
// the evaluation when ground truth exists, and the one-file report.html.
// `tunnelslam export` is a thin CLI over exportRun; `tunnelslam run` calls
// it at the end.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tslam/app/export/monitor_check.hpp"
#include "tslam/app/export/radiation_map.hpp"
#include "tslam/app/export/reconstruction.hpp"

namespace tslam::app::exports {

struct ExportOptions {
  // Fixed monitors table; empty: <run>/sim/monitors.csv when it exists, else no comparison.
  std::filesystem::path monitors_file;
  std::filesystem::path out_dir;  // empty: the run folder
  MonitorCriterion criterion;
  PlacementOptions placement;
  ReconstructionOptions reconstruction;
  int top_view_max_side_px = 1400;  // the top view's longer side
  double error_bin_m = 100.0;       // error against distance: bin width
  double rpe_delta_m = 10.0;        // relative pose error over this distance travelled
  // Only radiation.csv and the verdicts (monitors.csv, monitor_evidence.csv),
  // no map, plots or report: what `bench monitors` needs of each run.
  bool verdicts_only = false;
};

// With the simulator's truth: how the verdicts found the faulty monitors.
// "Flagged" is suspect or disagrees; monitors the robot did not pass are
// counted apart.
struct DetectionScore {
  int faulty_surveyed = 0, faulty_flagged = 0;
  int healthy_surveyed = 0, healthy_flagged = 0;
  int faulty_not_surveyed = 0, healthy_not_surveyed = 0;
  std::vector<std::string> missed, false_alarms;  // monitor ids
};

struct ExportResult {
  std::size_t readings = 0, readings_unplaced = 0;
  std::vector<MonitorVerdict> verdicts;      // GGO placement
  std::vector<MonitorVerdict> verdicts_ekf;  // EKF-only placement
  std::vector<MonitorVerdict> verdicts_sms;  // SMS-only placement
  std::optional<DetectionScore> score;       // GGO, when sim/monitors_truth.csv exists
  std::optional<DetectionScore> score_ekf;
  std::vector<std::filesystem::path> files;  // written
};

// Throws ExportError naming the file (and line) of a missing or bad input.
ExportResult exportRun(const std::filesystem::path& run_dir, const ExportOptions& options = {});

// A few lines for the terminal: files, verdict counts, detection figures.
std::string formatExportResult(const ExportResult& result);

}  // namespace tslam::app::exports
