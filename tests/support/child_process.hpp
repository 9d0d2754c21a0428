#pragma once
// The built tunnelslam as a child process, for tests that talk to a run
// while it runs (signals, live devices).
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tslam::test {

// tunnelslam `args` (under the cross build's emulator when there is one),
// stdout and stderr to `log`, `env` ("NAME=value") added to its environment;
// killed if still running when the object goes away.
class ChildProcess {
 public:
  // Throws std::runtime_error if it cannot fork.
  ChildProcess(const std::vector<std::string>& args, const std::filesystem::path& log,
               std::vector<std::string> env = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  void signal(int sig) const;
  // The exit code (128 + signal when killed), or nullopt if still running after `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

}  // namespace tslam::test
