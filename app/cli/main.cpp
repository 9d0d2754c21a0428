// tunnelslam: graph SLAM for long tunnels. See `tunnelslam --help`.
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  namespace cli = tslam::app::cli;
  CLI::App app{"tunnelslam: graph SLAM for long, monotonous tunnels (EKF -> scan matching -> pose graph)"};
  app.require_subcommand(1);
  app.set_version_flag(
      "--version", [] { return cli::versionText(); }, "print version, build and compiled-in backends");
  cli::addVersionCommand(app);
  cli::addConfigCommand(app);
  cli::addSimCommand(app);
  cli::addExportCommand(app);
  cli::addRegisterCommand(app);
  cli::addRunCommand(app);
  cli::addEvalCommand(app);
  cli::addGraphCommand(app);
  cli::addLogCommand(app);
  cli::addRecordCommand(app);
  [[maybe_unused]] CLI::App& bench = cli::addBenchCommand(app);
  cli::addBenchEstimationCommand(bench);
  cli::addBenchMonitorsCommand(bench);
  cli::addCalibrateCommand(app);
  cli::addBenchCalibrationCommand(bench);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? cli::kOk : cli::kUsage;
  } catch (const cli::CommandFailure& e) {
    std::cerr << "tunnelslam: error: " << e.what() << "\n";
    return e.exitCode();
  } catch (const std::exception& e) {
    std::cerr << "tunnelslam: error: " << e.what() << "\n";
    return cli::kFailure;
  }
  return cli::kOk;
}
