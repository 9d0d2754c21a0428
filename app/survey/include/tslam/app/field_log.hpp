#pragma once
// The field log as the app uses it: what a recording carries besides the
// sensor streams (the site the run used: frame, start pose, doors and
// monitors, as a `tslam.site` metadata record) and the survey input a
// replay of it makes.
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tslam/app/site.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/hal/log/log_config.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/replay_source.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app {

inline constexpr const char* kSiteMetadataName = "tslam.site";

// Lossless (shortest round-trip doubles, the 3x4 matrices row-major).
hal::log::Metadata siteMetadata(const SiteInfo& site);
// The log's tslam.site record, if it has one; throws hal::log::LogError
// naming the file and entry when it is malformed. A record of an older log
// without frame, monitors or door sigmas reads them as empty / 0.
std::optional<SiteInfo> readSite(const hal::log::McapReader& reader);

// Records every message of a source (the simulator, live devices until
// they end) to `path` with `config`'s recorder settings, waiting for the
// writer rather than dropping; `site` goes in as a tslam.site record;
// after_each is called after every message (the watchdog's heartbeat).
// Returns the recorder's counters (stop_reason set if it stopped early,
// e.g. a full disk).
hal::log::RecorderStats recordSource(hal::MessageSource& source, const std::filesystem::path& path,
                                     const hal::log::LogConfig& config, const std::optional<SiteInfo>& site,
                                     const std::function<void()>& after_each = {});

// The recorder of a run (log.enabled), at logFilePath(config, out_dir, now),
// with the site; feed it from SurveyOptions::tap (surveyTap).
std::shared_ptr<hal::log::Recorder> startSurveyLog(const hal::log::LogConfig& config,
                                                   const std::filesystem::path& out_dir,
                                                   const std::optional<SiteInfo>& site);
// Records each message; a LIDAR scan only when `scans_too` (a source that
// also serves the raw packets records those: the scan is derived from them).
std::function<void(const hal::SensorMessage&)> surveyTap(std::shared_ptr<hal::log::Recorder> recorder, bool scans_too);

// `tunnelslam run` with log.enabled: starts the recorder and sets
// options.tap. The log records `site`, the site the run uses (none: no
// record, never another's). A simulated run's LIDAR also serves raw
// packets, recorded instead of the scans. Null when logging is off.
std::shared_ptr<hal::log::Recorder> startRunLog(Config& config, bool simulated, const std::optional<SiteInfo>& site,
                                                SurveyOptions& options);

// "field log: 12 files, 1234 messages written, 0 dropped, 12.3 MB"; the
// dropped count per topic and the stop reason when there are any.
std::string formatRecorderStats(const hal::log::RecorderStats& stats);

// A survey over a replayed log: its site if recorded (else none: the
// identity start and no doors), no ground truth.
SurveyInput replayInput(hal::log::ReplaySource& source);

// runSurvey over a replay of `log` (full speed): `tunnelslam run --replay`.
// Throws hal::log::LogError if the log is not complete.
SurveySummary runReplaySurvey(const Config& config, const std::filesystem::path& log, const SurveyOptions& options);

}  // namespace tslam::app
