// tunnelslam export: the radiation map, monitor verdicts, map, plots and the
// HTML report from a finished run's folder.
#include <iostream>

#include "commands.hpp"
#include "tslam/app/export/export_run.hpp"

namespace tslam::app::cli {

void addExportCommand(CLI::App& app) {
  struct Args {
    std::string run_dir, monitors_file, out_dir;
    exports::MonitorCriterion criterion;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "export", "radiation map, monitor verdicts, map.ply, plots and report.html from a finished run folder");
  cmd->add_option("--run", args->run_dir, "the run folder (what `tunnelslam run` wrote)")
      ->required()
      ->check(CLI::ExistingDirectory)
      ->type_name("DIR");
  cmd->add_option("--monitors", args->monitors_file,
                  "fixed monitors: CSV with id, reading_uSv_h and x,y,z or chainage_m (default: DIR/sim/monitors.csv)")
      ->check(CLI::ExistingFile)
      ->type_name("FILE");
  cmd->add_option("--out", args->out_dir, "output folder (default: the run folder)")
      ->check(kOutputPath)->type_name("DIR");
  cmd->add_option("--radius", args->criterion.radius_m, "metres: readings this close to a monitor are compared")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--tolerance", args->criterion.relative_tolerance,
                  "relative tolerance of a monitor against the robot (calibration, placement)")
      ->check(kNonNegative)
      ->capture_default_str();
  cmd->add_option("--false-alarm-rate", args->criterion.false_alarm_rate,
                  "probability a healthy monitor is flagged; sets the |z| threshold (0.01: 2.58 sigma)")
      ->check(CLI::Range(1e-9, 0.5))
      ->capture_default_str();
  cmd->callback([args] {
    exports::ExportOptions options;
    options.monitors_file = args->monitors_file;
    options.out_dir = args->out_dir;
    options.criterion = args->criterion;
    try {
      const auto result = exports::exportRun(args->run_dir, options);
      std::cout << "export of " << args->run_dir << "\n"
                << exports::formatExportResult(result) << "report in "
                << (args->out_dir.empty() ? args->run_dir : args->out_dir) << "/report.html\n";
    } catch (const exports::ExportError& e) {
      throw CommandFailure(std::string("export: ") + e.what());
    }
  });
}

}  // namespace tslam::app::cli
