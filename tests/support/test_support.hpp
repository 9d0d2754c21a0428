#pragma once
// Shared test helpers: the data directory, visible skips, temporary
// folders and running the tunnelslam executable.
#include <filesystem>
#include <optional>
#include <string>

namespace tslam::test {

// The checkout's top folder (files of the project itself: the systemd unit).
std::filesystem::path sourceDir();

// TSLAM_DATA_DIR, or ../shared/data beside the checkout; nullopt if absent.
std::optional<std::filesystem::path> dataDir();

// Prints "TSLAM-SKIP: reason" so CTest reports the test as skipped.
void skip(const std::string& reason);

// A fresh empty folder, removed when the object goes away.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const noexcept { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// A path in single quotes, for the command lines below.
std::string quoted(const std::filesystem::path& path);

// Runs the built tunnelslam executable with `args` (shell-quoted by caller).
CommandResult runTunnelslam(const std::string& args);

std::string readFile(const std::filesystem::path& path);
void writeFile(const std::filesystem::path& path, const std::string& content);

}  // namespace tslam::test

// Skips the current test case (prints the marker and returns).
#define TSLAM_SKIP(reason)       \
  do {                           \
    ::tslam::test::skip(reason); \
    return;                      \
  } while (0)
