// tunnelslam bench: the parent of every benchmark command (bench registration,
// bench estimation, ...). Each prints figures; none is part of the test suite.
#include "commands.hpp"

namespace tslam::app::cli {

CLI::App& addBenchCommand(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "benchmarks that print speed and accuracy figures");
  bench->require_subcommand(1);
  return *bench;
}

}  // namespace tslam::app::cli
