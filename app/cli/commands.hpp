#pragma once
// Each `tunnelslam` subcommand registers itself on the CLI from its own
// cmd_*.cpp file. A command reports failure by throwing CommandFailure (or
// any std::exception); main() turns that into a message and an exit code.
#include <CLI/CLI.hpp>
#include <atomic>
#include <stdexcept>

namespace tslam::app::cli {

// Exit codes of every command (docs/formats.md, "Exit codes"): 0 complete;
// 1 an error; 2 a usage error; 3 completed, but the field log is incomplete
// (the recorder stopped: disk full, file too large, write error); 130
// stopped by a signal, the outputs written and marked partial.
enum ExitCode : int { kOk = 0, kFailure = 1, kUsage = 2, kLogIncomplete = 3, kInterrupted = 130 };

class CommandFailure : public std::runtime_error {
 public:
  explicit CommandFailure(const std::string& what, int exit_code = kFailure)
      : std::runtime_error(what), exit_code_(exit_code) {}
  int exitCode() const noexcept { return exit_code_; }

 private:
  int exit_code_;
};

void addConfigCommand(CLI::App& app);
void addSimCommand(CLI::App& app);
void addExportCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
void addVersionCommand(CLI::App& app);
void addRegisterCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);
void addGraphCommand(CLI::App& app);
void addLogCommand(CLI::App& app);
void addRecordCommand(CLI::App& app);
// Returns the `bench` parent; bench subcommands are added to it.
CLI::App& addBenchCommand(CLI::App& app);
void addBenchEstimationCommand(CLI::App& bench);
void addBenchMonitorsCommand(CLI::App& bench);
void addCalibrateCommand(CLI::App& app);  // and its bench below
void addBenchCalibrationCommand(CLI::App& bench);

std::string versionText();

// Ctrl-C and SIGTERM ask the running command to stop cleanly (stopFlag()
// turns true); a second signal exits at once (130). In cmd_run.cpp.
void installStopSignals();
const std::atomic<bool>& stopFlag() noexcept;

// Option checks whose message says what is wanted ("--duration: must be > 0,
// got 0") and refuse NaN and infinities. CLI11 2.1's PositiveNumber prints
// its range up to DBL_MAX instead and lets NaN through (a NaN compares false
// with both ends of its range).
extern const CLI::Validator kPositive;
extern const CLI::Validator kNonNegative;
// An output file or folder: not empty, and no control characters (a newline
// from an unterminated quote would make a folder named "abc\n").
extern const CLI::Validator kOutputPath;
// What is wrong with `path` as an output name ("" if nothing).
std::string controlCharacterIn(const std::string& path);

}  // namespace tslam::app::cli
