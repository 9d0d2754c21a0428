#pragma once
// The `log` section of the configuration: whether and where a survey's
// sensor streams are recorded, and how (RecorderConfig).
#include <string>

#include "tslam/hal/log/recorder.hpp"

namespace tslam::hal::log {

struct LogConfig {
  bool enabled = false;  // record every sensor stream during `tunnelslam run`
  // Folder of the log files; "" : the run's output folder.
  std::string folder;
  // File name; "{time}" becomes the UTC start of the recording (20261213T145000Z).
  std::string file_name = "field_log.mcap";
  std::string compression = "zstd";  // zstd | lz4 | none (RecorderConfig::compression)
  RecorderConfig recorder;           // its `compression` is set from the string above
};

// The recorder settings with `compression` applied; throws LogError for an unknown name.
RecorderConfig recorderConfig(const LogConfig& config);
// The first file's path: folder (or `default_folder`) / file_name, {time} replaced by `utc_compact`.
std::filesystem::path logFilePath(const LogConfig& config, const std::filesystem::path& default_folder,
                                  const std::string& utc_compact);
// Now, as 20261213T145000Z.
std::string utcCompactNow();

}  // namespace tslam::hal::log
