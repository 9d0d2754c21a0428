#include "tslam/app/self_test.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

namespace tslam::app::service {

namespace fs = std::filesystem;

namespace {

// "YYYY-MM-DD" as seconds since the epoch (UTC midnight); nullopt if malformed.
std::optional<std::int64_t> parseDate(const std::string& text) {
  int y = 0;
  unsigned m = 0, d = 0;
  char dash1 = 0, dash2 = 0;
  std::istringstream in(text);
  in >> y >> dash1 >> m >> dash2 >> d;
  if (!in || dash1 != '-' || dash2 != '-' || m < 1 || m > 12 || d < 1 || d > 31 || !in.eof()) return std::nullopt;
  std::tm date{};
  date.tm_year = y - 1900;
  date.tm_mon = static_cast<int>(m) - 1;
  date.tm_mday = static_cast<int>(d);
  return static_cast<std::int64_t>(::timegm(&date));
}

fs::path nearestExisting(fs::path folder) {
  folder = fs::absolute(folder);
  while (!fs::exists(folder) && folder.has_parent_path() && folder != folder.parent_path())
    folder = folder.parent_path();
  return folder;
}

CheckResult result(const std::string& name, bool ok, std::string detail) {
  return {name, ok, std::move(detail), blinkCodeOf(name)};
}

std::string describeHealth(const hal::Health& h) {
  std::string text = hal::toString(h.state);
  if (!h.reason.empty()) text += " (" + h.reason + ")";
  return text + ", " + std::to_string(h.messages) + " messages";
}

}  // namespace

bool SelfTestReport::ok() const { return firstFailure() == nullptr; }

const CheckResult* SelfTestReport::firstFailure() const {
  const auto failed = std::find_if(checks.begin(), checks.end(), [](const CheckResult& c) { return !c.ok; });
  return failed == checks.end() ? nullptr : &*failed;
}

int blinkCodeOf(const std::string& check) {
  static const std::map<std::string, int> codes{{"config", 1}, {"disk", 2},  {"clock", 3},  {"encoders", 4},
                                                {"imu", 5},    {"lidar", 6}, {"camera", 7}, {"radiation", 8}};
  const auto found = codes.find(check);
  return found == codes.end() ? 9 : found->second;
}

CheckResult checkConfig(const Config& config) {
  if (!parseDate(config.service.clock_not_before))
    return result("config", false,
                  "service.clock_not_before: '" + config.service.clock_not_before + "' is no date YYYY-MM-DD");
  const fs::path out = config.run.out_dir;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return result("config", false, "run.out_dir: cannot create " + out.string() + ": " + ec.message());
  const fs::path probe = out / ".self-test";
  std::ofstream(probe) << "tunnelslam self-test\n";
  const bool writable = fs::exists(probe, ec);
  fs::remove(probe, ec);
  if (!writable) return result("config", false, "run.out_dir: cannot write in " + out.string());
  return result("config", true, "valid; outputs in " + out.string());
}

CheckResult checkDiskSpace(const fs::path& folder, double min_free_mb) {
  const fs::path where = nearestExisting(folder);
  struct statvfs fs_info {};
  if (::statvfs(where.c_str(), &fs_info) != 0)
    return result("disk", false, "cannot read the free space of " + where.string());
  const double free_mb = static_cast<double>(fs_info.f_bavail) * static_cast<double>(fs_info.f_frsize) / 1e6;
  std::ostringstream detail;
  detail << std::fixed << std::setprecision(0) << free_mb << " MB free in " << where.string() << " (need "
         << min_free_mb << " MB)";
  return result("disk", free_mb >= min_free_mb, detail.str());
}

CheckResult checkClock(std::chrono::system_clock::time_point now, const std::string& not_before) {
  const auto limit = parseDate(not_before);
  if (!limit) return result("clock", false, "clock_not_before '" + not_before + "' is no date YYYY-MM-DD");
  const std::time_t now_s = std::chrono::system_clock::to_time_t(now);
  std::ostringstream shown;
  shown << std::put_time(std::gmtime(&now_s), "%Y-%m-%dT%H:%M:%SZ");
  if (now_s < *limit)
    return result("clock", false, "wall clock " + shown.str() + " is before " + not_before + ": unset");
  return result("clock", true, shown.str());
}

std::vector<CheckResult> checkDevices(const hal::MessageSource& source, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  // Two messages, not one: a device that speaks once and then drops off the
  // bus looked healthy to a poll that fell between the two events.
  const auto delivering = [](const hal::StreamHealth& s) {
    return s.health.state == hal::HealthState::ok && s.health.messages >= 2;
  };
  std::vector<hal::StreamHealth> health = source.health();
  while (!std::all_of(health.begin(), health.end(), delivering) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    health = source.health();
  }
  std::vector<CheckResult> results;
  for (const auto& s : health) {
    const std::string detail = describeHealth(s.health);
    results.push_back(delivering(s) ? result(s.stream, true, detail)
                                    : result(s.stream, false,
                                             "no data within " + std::to_string(timeout.count()) + " ms: " + detail));
  }
  return results;
}

SelfTestReport runSelfTest(const Config& config, const hal::MessageSource* devices,
                           std::chrono::system_clock::time_point now) {
  SelfTestReport report;
  report.checks.push_back(checkConfig(config));
  report.checks.push_back(checkDiskSpace(config.run.out_dir, config.service.min_free_disk_mb));
  report.checks.push_back(checkClock(now, config.service.clock_not_before));
  if (devices) {
    const auto timeout = std::chrono::milliseconds(static_cast<std::int64_t>(config.service.device_timeout_s * 1000));
    for (auto& device : checkDevices(*devices, timeout)) report.checks.push_back(std::move(device));
  }
  return report;
}

std::string formatSelfTest(const SelfTestReport& report) {
  std::ostringstream out;
  const CheckResult* failure = report.firstFailure();
  out << "self-test " << (failure ? "FAILED (blink code " + std::to_string(failure->blink_code) + ")" : "passed")
      << "\n";
  for (const auto& c : report.checks)
    out << "  " << std::left << std::setw(10) << c.name << (c.ok ? "ok    " : "FAIL  ") << c.detail << "\n";
  return out.str();
}

void writeSelfTest(const fs::path& path, const SelfTestReport& report) {
  nlohmann::json j;
  j["ok"] = report.ok();
  j["blink_code"] = report.firstFailure() ? report.firstFailure()->blink_code : 0;
  j["checks"] = nlohmann::json::array();
  for (const auto& c : report.checks)
    j["checks"].push_back({{"name", c.name}, {"ok", c.ok}, {"detail", c.detail}, {"blink_code", c.blink_code}});
  std::ofstream out(path);
  out << std::setw(2) << j << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace tslam::app::service
