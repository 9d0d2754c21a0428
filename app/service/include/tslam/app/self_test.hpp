#pragma once
// The start-up self-test of the onboard service: the configuration, the
// disk, the clock and every configured live device, each a check with the
// blink code the status LED shows when it is the first to fail
// (docs/deployment.md lists the codes).
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "tslam/app/config.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::app::service {

struct CheckResult {
  std::string name;  // "config", "disk", "clock", or a device stream ("lidar", ...)
  bool ok = false;
  std::string detail;  // what was found; for a failure, what is wrong
  int blink_code = 0;  // shown on the status LED when this is the first failure
};

struct SelfTestReport {
  std::vector<CheckResult> checks;
  bool ok() const;
  // The first failed check, or nullptr.
  const CheckResult* firstFailure() const;
};

// Blink code of each check: config 1, disk 2, clock 3, encoders 4, imu 5,
// lidar 6, camera 7, radiation 8 (any other device stream 9).
int blinkCodeOf(const std::string& check);

// The configuration's own service settings and an output folder that can be created and written.
CheckResult checkConfig(const Config& config);
// At least min_free_mb free in the file system holding `folder` (or its nearest existing parent).
CheckResult checkDiskSpace(const std::filesystem::path& folder, double min_free_mb);
// The wall clock is not before `not_before` (YYYY-MM-DD): an unset clock
// would stamp the outputs and the field log with 1970.
CheckResult checkClock(std::chrono::system_clock::time_point now, const std::string& not_before);
// Waits up to `timeout` until every stream of `source` is ok and has
// delivered data (health()), without consuming any message: one result per
// stream, a failure naming the state and the reason.
std::vector<CheckResult> checkDevices(const hal::MessageSource& source, std::chrono::milliseconds timeout);

// All of the above; `devices` may be null (no live devices configured).
SelfTestReport runSelfTest(const Config& config, const hal::MessageSource* devices,
                           std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

// The report as printed (one line per check) and as written to self_test.json.
std::string formatSelfTest(const SelfTestReport& report);
void writeSelfTest(const std::filesystem::path& path, const SelfTestReport& report);

}  // namespace tslam::app::service
