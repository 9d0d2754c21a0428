#include "tslam/app/field_log.hpp"

#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tslam/app/log_results.hpp"

namespace tslam::app {

namespace {

using Json = nlohmann::json;
using hal::log::LogError;

Json matrixJson(const Eigen::Isometry3d& T) {
  Json m = Json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(T.matrix()(r, c));
  return m;
}

Eigen::Isometry3d matrixFrom(const Json& m) {
  if (!m.is_array() || m.size() != 12) throw std::invalid_argument("a pose must be 12 numbers (3x4, row-major)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = m.at(static_cast<std::size_t>(4 * r + c)).get<double>();
  return T;
}

const std::string& entry(const hal::log::Metadata& m, const std::string& key, const std::string& where) {
  const auto it = m.entries.find(key);
  if (it == m.entries.end()) throw LogError(where + ": no entry '" + key + "'");
  return it->second;
}

}  // namespace

hal::log::Metadata siteMetadata(const SiteInfo& site) {
  Json doors = Json::array();
  for (const KnownDoor& d : site.doors)
    doors.push_back({{"id", d.id},
                     {"T_world_door", matrixJson(d.T_world_door)},
                     {"wall_thickness_m", d.wall_thickness_m},
                     {"sigma_position_m", d.sigma_position_m},
                     {"sigma_heading_deg", d.sigma_heading_deg}});
  Json monitors = Json::array();
  for (const SiteMonitor& m : site.monitors)
    monitors.push_back(
        {{"id", m.id}, {"p_world", {m.p_world.x(), m.p_world.y(), m.p_world.z()}}, {"reading_uSv_h", m.reading_uSv_h}});
  return {kSiteMetadataName,
          {{"frame", site.frame},
           {"T_world_start", matrixJson(site.T_world_start).dump()},
           {"doors", doors.dump()},
           {"monitors", monitors.dump()}}};
}

namespace {

SiteInfo siteFrom(const hal::log::Metadata& m, const std::string& where) {
  SiteInfo site;
  if (const auto it = m.entries.find("frame"); it != m.entries.end()) site.frame = it->second;
  site.T_world_start = matrixFrom(Json::parse(entry(m, "T_world_start", where)));
  for (const Json& d : Json::parse(entry(m, "doors", where)))
    site.doors.push_back({d.at("id").get<std::string>(), matrixFrom(d.at("T_world_door")),
                          d.at("wall_thickness_m").get<double>(), d.value("sigma_position_m", 0.0),
                          d.value("sigma_heading_deg", 0.0)});
  if (const auto it = m.entries.find("monitors"); it != m.entries.end())
    for (const Json& j : Json::parse(it->second)) {
      const Json& p = j.at("p_world");
      site.monitors.push_back({j.at("id").get<std::string>(),
                               Eigen::Vector3d(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()),
                               j.at("reading_uSv_h").get<double>()});
    }
  return site;
}

}  // namespace

std::optional<SiteInfo> readSite(const hal::log::McapReader& reader) {
  for (const hal::log::Metadata& m : reader.metadata()) {
    if (m.name != kSiteMetadataName) continue;
    const std::string where = reader.path().string() + ": metadata " + kSiteMetadataName;
    try {
      return siteFrom(m, where);
    } catch (const LogError&) {
      throw;
    } catch (const std::exception& e) {
      throw LogError(where + ": " + e.what());
    }
  }
  return std::nullopt;
}

hal::log::RecorderStats recordSource(hal::MessageSource& source, const std::filesystem::path& path,
                                     const hal::log::LogConfig& config, const std::optional<SiteInfo>& site,
                                     const std::function<void()>& after_each) {
  hal::log::RecorderConfig recorder_config = hal::log::recorderConfig(config);
  recorder_config.wait_when_full = true;
  if (!path.parent_path().empty()) std::filesystem::create_directories(path.parent_path());
  hal::log::Recorder recorder(path, recorder_config);
  if (site) recorder.addMetadata(siteMetadata(*site));
  while (auto message = source.next()) {
    if (!recorder.record(std::move(*message)) && recorder.stats().stopped) break;
    if (after_each) after_each();
  }
  recorder.close();
  return recorder.stats();
}

std::shared_ptr<hal::log::Recorder> startSurveyLog(const hal::log::LogConfig& config,
                                                   const std::filesystem::path& out_dir,
                                                   const std::optional<SiteInfo>& site) {
  const auto path = hal::log::logFilePath(config, out_dir, hal::log::utcCompactNow());
  std::filesystem::create_directories(path.parent_path());
  auto recorder = std::make_shared<hal::log::Recorder>(path, hal::log::recorderConfig(config));
  if (site) recorder->addMetadata(siteMetadata(*site));
  return recorder;
}

std::function<void(const hal::SensorMessage&)> surveyTap(std::shared_ptr<hal::log::Recorder> recorder, bool scans_too) {
  return [recorder = std::move(recorder), scans_too](const hal::SensorMessage& message) {
    if (scans_too || !std::holds_alternative<hal::LidarScan>(message)) recorder->record(message);
  };
}

std::shared_ptr<hal::log::Recorder> startRunLog(Config& config, bool simulated, const std::optional<SiteInfo>& site,
                                                SurveyOptions& options) {
  if (!config.log.enabled) return nullptr;
  bool scans_too = true;
  if (simulated && config.sim.lidar.output == "scans") {
    config.sim.lidar.output = "both";
    scans_too = false;
  }
  auto recorder = startSurveyLog(config.log, options.out_dir, site);
  options.tap = surveyTap(recorder, scans_too);
  options.on_keyframes = logResults(recorder);
  return recorder;
}

std::string formatRecorderStats(const hal::log::RecorderStats& s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(1) << "field log: " << s.files.size()
    << (s.files.size() == 1 ? " file" : " files") << " ("
    << (s.files.empty() ? std::string("none") : s.files.front().string()) << (s.files.size() > 1 ? ", ..." : "")
    << "), " << s.written << " messages written, " << s.dropped << " dropped, " << static_cast<double>(s.bytes) / 1e6
    << " MB\n";
  for (const auto& c : s.channels)
    if (c.dropped > 0) o << "  dropped " << c.topic << ": " << c.dropped << " of " << c.written + c.dropped << "\n";
  if (s.stopped) o << "  " << s.stop_reason << "\n";
  return o.str();
}

SurveyInput replayInput(hal::log::ReplaySource& source) {
  const auto& reader = source.reader();
  SurveyInput input;
  input.name = "replay:" + reader.path().string();
  input.source = &source;
  input.site = readSite(reader);
  const auto& stats = reader.statistics();
  input.expected_duration_s = static_cast<double>(stats.message_end_time - stats.message_start_time) * 1e-9;
  return input;
}

SurveySummary runReplaySurvey(const Config& config, const std::filesystem::path& log, const SurveyOptions& options) {
  hal::log::ReplaySource source(log);
  SurveySummary summary = runSurvey(config, replayInput(source), options);
  std::uint64_t decoded = 0, undecodable = 0;
  for (const hal::StreamHealth& stream : source.health()) {
    decoded += stream.health.messages;
    undecodable += stream.health.garbage;
  }
  // A log of nothing but garbage would otherwise "succeed" with 0 keyframes.
  if (decoded == 0 && undecodable > 0)
    throw LogError(log.string() + ": every one of its " + std::to_string(undecodable) +
                   " sensor messages failed to decode: nothing was surveyed");
  if (undecodable > 0)
    std::cerr << "warning: " << log.string() << ": " << undecodable << " of " << decoded + undecodable
              << " sensor messages failed to decode and were skipped\n";
  return summary;
}

}  // namespace tslam::app
