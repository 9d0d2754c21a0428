// An independent reader: the official MCAP TypeScript library (@mcap/core,
// @mcap/support from npm, installed into the build folder) reads a log the
// Recorder wrote and compares it with a manifest of what was written.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "log_samples.hpp"
#include "test_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/message_codec.hpp"
#include "tslam/hal/log/recorder.hpp"

using namespace tslam::hal;
using namespace tslam::hal::log;

namespace {

std::string base64(const std::vector<std::uint8_t>& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < data.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t{data[i]} << 16) | (i + 1 < data.size() ? data[i + 1] << 8 : 0) |
                            (i + 2 < data.size() ? data[i + 2] : 0);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += i + 1 < data.size() ? table[(n >> 6) & 63] : '=';
    out += i + 2 < data.size() ? table[n & 63] : '=';
  }
  return out;
}

bool have(const char* tool) { return std::system((std::string(tool) + " --version >/dev/null 2>&1").c_str()) == 0; }

// Installs the two packages once per build folder; false when npm cannot.
bool installMcapPackages(const std::string& prefix) {
  if (std::filesystem::exists(prefix + "/node_modules/@foxglove/rosmsg-msgs-common/package.json")) return true;
  const std::string cmd = "npm install --prefix '" + prefix +
                          "' --no-audit --no-fund --loglevel=error @mcap/core@2 @mcap/support@1 @foxglove/rosmsg@5 "
                          "@foxglove/rosmsg2-serialization@3 @foxglove/rosmsg-msgs-common@3 >'" +
                          prefix + ".log' 2>&1";
  std::filesystem::create_directories(prefix);
  return std::system(cmd.c_str()) == 0;
}

// The manifest the script checks: channels, counts, time range and every message.
nlohmann::json manifestOf(const std::filesystem::path& path) {
  const McapReader reader(path);
  nlohmann::json manifest{{"profile", reader.profile()},
                          {"start_time", std::to_string(reader.statistics().message_start_time)},
                          {"end_time", std::to_string(reader.statistics().message_end_time)},
                          {"metadata_count", reader.metadata().size()},
                          {"channels", nlohmann::json::array()},
                          {"messages", nlohmann::json::array()}};
  for (const auto& [id, c] : reader.channels()) {
    const Schema& s = reader.schemas().at(c.schema_id);
    manifest["channels"].push_back({{"topic", c.topic},
                                    {"message_encoding", c.message_encoding},
                                    {"schema_name", s.name},
                                    {"schema_encoding", s.encoding},
                                    {"count", reader.statistics().channel_message_counts.at(id)}});
  }
  MessageCursor cursor(reader);
  while (auto m = cursor.next()) {
    const Channel& c = reader.channels().at(m->channel_id);
    nlohmann::json entry{{"topic", c.topic},
                         {"sequence", m->sequence},
                         {"log_time", std::to_string(m->log_time)},
                         {"data_b64", base64(m->data)}};
    if (c.message_encoding == "json") entry["json"] = nlohmann::json::parse(m->data).dump();
    // What a viewer must see after decoding the message from its schema alone.
    if (const auto kind = sensorKindOf(c)) {
      const SensorMessage decoded = decodeMessage(c, m->data, timeFromNanoseconds(static_cast<std::int64_t>(m->log_time)), "t");
      entry["stamped"] = true;
      if (const auto* scan = std::get_if<LidarScan>(&decoded)) entry["width"] = scan->points.size();
      if (const auto* frame = std::get_if<RgbdFrame>(&decoded)) entry["width"] = frame->intrinsics.width;
    }
    manifest["messages"].push_back(entry);
  }
  return manifest;
}

}  // namespace

TEST_CASE("the official @mcap/core reader reads our logs and decodes every channel from its embedded schema") {
  if (!have("node") || !have("npm"))
    TSLAM_SKIP("node or npm not installed: the independent MCAP reader check needs them");
  const std::string prefix = TSLAM_LOG_NPM_DIR;
  if (!installMcapPackages(prefix))
    TSLAM_SKIP("npm could not install @mcap/core and @mcap/support (offline?); see " + prefix + ".log");

  for (const Compression c : {Compression::zstd, Compression::lz4, Compression::none}) {
    INFO("compression " << compressionName(c));
    tslam::test::TempDir dir;
    RecorderConfig config;
    config.compression = c;
    config.chunk_size_bytes = 8 * 1024;
    config.min_free_space_mb = 0;
    {
      Recorder recorder(dir / "run.mcap", config);
      const auto poses = recorder.addChannel(poseChannelSpec("/poses/ekf"));
      for (int i = 0; i < 25; ++i) {
        for (SensorMessage& m : tslam::test::everyMessageType(i)) recorder.record(std::move(m));
        recorder.record(poses, timeFromSeconds(0.1 * i),
                        poseJson(timeFromSeconds(0.1 * i), Eigen::Isometry3d::Identity(), "world", "robot"));
      }
    }
    const nlohmann::json manifest = manifestOf(dir / "run.mcap");
    REQUIRE(manifest["messages"].size() == 25 * (kSensorKinds + 1));
    tslam::test::writeFile(dir / "manifest.json", manifest.dump());
    const std::string cmd = "node '" TSLAM_LOG_CHECK_SCRIPT "' '" + prefix + "' '" + (dir / "run.mcap").string() +
                            "' '" + (dir / "manifest.json").string() + "' >'" + (dir / "out.txt").string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    const std::string out = tslam::test::readFile(dir / "out.txt");
    INFO(out);
    CHECK(rc == 0);
    CHECK_THAT(out, Catch::Contains("mcap-check: ok"));
  }
}
