#include "tslam/hal/log/log_config.hpp"

#include <ctime>

namespace tslam::hal::log {

RecorderConfig recorderConfig(const LogConfig& config) {
  RecorderConfig r = config.recorder;
  r.compression = compressionFromName(config.compression);
  return r;
}

std::filesystem::path logFilePath(const LogConfig& config, const std::filesystem::path& default_folder,
                                  const std::string& utc_compact) {
  std::string name = config.file_name;
  if (const auto at = name.find("{time}"); at != std::string::npos) name.replace(at, 6, utc_compact);
  return (config.folder.empty() ? default_folder : std::filesystem::path(config.folder)) / name;
}

std::string utcCompactNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%dT%H%M%SZ", &utc);
  return text;
}

}  // namespace tslam::hal::log
