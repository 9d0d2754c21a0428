// tunnelslam log info / export / recover on logs written by the Recorder.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"
#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/recorder.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"
#include "tslam/registration/cloud_io.hpp"

using Catch::Contains;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;
namespace hal = tslam::hal;
namespace vlp = tslam::hal::codec::vlp16;

namespace {

using tslam::test::quoted;

constexpr int kImu = 400;                      // 2 s at 200 Hz, minus a hole
constexpr int kHoleFrom = 100, kHoleTo = 200;  // 0.5 s without IMU
constexpr int kPackets = 50;                   // 15 packets per rotation: 3 complete scans

hal::ImuSample imuAt(int i) {
  return {hal::timeFromNanoseconds(5'000'000LL * i + 1), {0.001 * i, -0.25, 1.0 / 3.0}, {0.1, -9.80665, 3.0 + i}};
}

// A VLP-16 packet whose blocks step 2 degrees, every laser at 2 m + 2 mm * laser.
hal::LidarPacket packetAt(int i) {
  vlp::PacketFields f;
  for (std::size_t b = 0; b < vlp::kBlocksPerPacket; ++b)
    f.azimuth_cdeg[b] =
        static_cast<std::uint16_t>(((static_cast<std::size_t>(i) * vlp::kBlocksPerPacket + b) * 200) % 36000);
  for (auto& sequence : f.returns)
    for (std::size_t l = 0; l < vlp::kLasers; ++l) sequence[l] = {static_cast<std::uint16_t>(1000 + l), 50};
  const auto stamp = hal::timeFromNanoseconds(1'326'000LL * i);
  f.timestamp_us = static_cast<std::uint32_t>(1326 * i);
  return {stamp, vlp::encodePacket(f)};
}

// Small chunks, so cut and corrupt files still have many complete chunks.
std::filesystem::path writeLog(const std::filesystem::path& path) {
  hal::log::RecorderConfig config;
  config.chunk_size_bytes = 16 * 1024;
  config.min_free_space_mb = 0;
  config.wait_when_full = true;
  hal::log::Recorder recorder(path, config);
  for (int i = 0; i < kImu; ++i)
    if (i < kHoleFrom || i >= kHoleTo) recorder.record(imuAt(i));
  for (int i = 0; i < kPackets; ++i) recorder.record(packetAt(i));
  recorder.record(hal::RadiationReading{hal::timeFromNanoseconds(1'000'000'000), 135, 1.0, 0.25});
  recorder.close();
  REQUIRE(recorder.stats().dropped == 0);
  return path;
}

}  // namespace

TEST_CASE("log info reports channels, counts, rates, span and gaps, as text and JSON") {
  TempDir dir;
  const auto log = writeLog(dir / "survey.mcap");
  const auto js = runTunnelslam("log info " + quoted(log) + " --json");
  REQUIRE(js.exit_code == 0);
  const auto j = nlohmann::json::parse(js.out);
  CHECK(j["messages"] == (kImu - (kHoleTo - kHoleFrom)) + kPackets + 1);
  CHECK(j["compression"] == "zstd");
  CHECK(j["chunks"].get<int>() > 3);
  std::map<std::string, nlohmann::json> by_topic;
  for (const auto& c : j["channels"]) by_topic[c["topic"]] = c;
  REQUIRE(by_topic.count("/imu"));
  const auto& imu = by_topic["/imu"];
  CHECK(imu["messages"] == kImu - (kHoleTo - kHoleFrom));
  CHECK(imu["median_interval_s"].get<double>() == Approx(0.005));
  CHECK(imu["gap_count"] == 1);
  CHECK(imu["longest_gap_s"].get<double>() == Approx(0.005 * (kHoleTo - kHoleFrom + 1)));
  CHECK(imu["gaps"][0]["start_s"].get<double>() == Approx(0.005 * (kHoleFrom - 1)));
  CHECK(imu["dropped"] == 0);
  CHECK(imu["first_s"].get<double>() == Approx(1e-9));
  CHECK(imu["last_s"].get<double>() == Approx(0.005 * (kImu - 1)));
  const auto& packets = by_topic["/lidar_packets"];
  CHECK(packets["messages"] == kPackets);
  CHECK(packets["rate_hz"].get<double>() == Approx(1.0 / 1.326e-3).epsilon(1e-6));
  CHECK(packets["gap_count"] == 0);
  // Each packet's record holds its 1206 bytes plus the record's own fields.
  CHECK(packets["record_bytes"].get<double>() / kPackets == Approx(1206 + 31 + 4).margin(8));

  const auto text = runTunnelslam("log info " + quoted(log));
  REQUIRE(text.exit_code == 0);
  CHECK_THAT(text.out, Contains("/imu") && Contains("/lidar_packets") && Contains("/radiation") &&
                           Contains("gap after 0.495000001 s: 0.505 s without a message"));
}

TEST_CASE("log export writes a JSON channel as CSV with exact times and values") {
  TempDir dir;
  const auto log = writeLog(dir / "survey.mcap");
  const auto r = runTunnelslam("log export " + quoted(log) + " --channel imu -o " + quoted(dir / "imu.csv"));
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("300 rows of /imu"));
  std::istringstream csv(tslam::test::readFile(dir / "imu.csv"));
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  CHECK(header ==
        "t,sequence,angular_velocity_rad_s.x,angular_velocity_rad_s.y,angular_velocity_rad_s.z,"
        "linear_acceleration_m_s2.x,linear_acceleration_m_s2.y,linear_acceleration_m_s2.z");
  CHECK(first == "0.000000001,0,0.0,-0.25,0.3333333333333333,0.1,-9.80665,3.0");
  int rows = 1;
  for (std::string line; std::getline(csv, line);) ++rows;
  CHECK(rows == kImu - (kHoleTo - kHoleFrom));

  const auto to_stdout = runTunnelslam("log export " + quoted(log) + " --channel /radiation");
  REQUIRE(to_stdout.exit_code == 0);
  CHECK(to_stdout.out == "t,sequence,counts,dose_rate_uSv_h,interval_s\n1.000000000,0,135,0.25,1.0\n");
}

TEST_CASE("log export decodes LIDAR packets into one cloud file per rotation") {
  TempDir dir;
  const auto log = writeLog(dir / "survey.mcap");
  vlp::ScanAssembler assembler;
  std::vector<hal::LidarScan> scans;
  for (int i = 0; i < kPackets; ++i)
    if (auto s = assembler.add(packetAt(i))) scans.push_back(*s);
  REQUIRE(scans.size() >= 2);
  const auto r = runTunnelslam("log export " + quoted(log) + " --channel /lidar_packets -o " + quoted(dir / "clouds"));
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains(std::to_string(scans.size()) + " clouds of /lidar_packets"));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir / "clouds")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() == scans.size());
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const auto cloud = tslam::registration::readCloud(files[k]).cloud;
    REQUIRE(cloud.size() == scans[k].points.size());
    CHECK(cloud.positions[7].x() == scans[k].points[7].x);
    CHECK(cloud.rings[7] == scans[k].points[7].ring);
  }
  const auto pcd = runTunnelslam("log export " + quoted(log) + " --channel /lidar_packets --format pcd --max 1 -o " +
                                 quoted(dir / "pcd"));
  REQUIRE(pcd.exit_code == 0);
  CHECK(std::distance(std::filesystem::directory_iterator(dir / "pcd"), {}) == 1);
}

TEST_CASE("log export names the channels a log has when asked for another") {
  TempDir dir;
  const auto log = writeLog(dir / "survey.mcap");
  const auto r = runTunnelslam("log export " + quoted(log) + " --channel /camera");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("no channel '/camera'") && Contains("/imu") && Contains("/lidar_packets"));
  CHECK(runTunnelslam("log export " + quoted(log)).exit_code == 2);  // --channel is required
}

TEST_CASE("log recover rebuilds a cut log and reports a corrupt chunk by its offset") {
  TempDir dir;
  const auto log = writeLog(dir / "survey.mcap");
  const std::string bytes = tslam::test::readFile(log);
  const hal::log::McapReader original(log);
  const auto& chunks = original.chunkIndexes();
  REQUIRE(chunks.size() > 3);

  // Cut in the middle of the third chunk: the first two survive.
  const auto cut_at = chunks[2].chunk_start_offset + chunks[2].chunk_length / 2;
  tslam::test::writeFile(dir / "cut.mcap", bytes.substr(0, cut_at));
  const auto refused = runTunnelslam("log info " + quoted(dir / "cut.mcap"));
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Contains("tunnelslam log recover"));
  const auto cut = runTunnelslam("log recover " + quoted(dir / "cut.mcap") + " -o " + quoted(dir / "cut_fixed.mcap"));
  REQUIRE(cut.exit_code == 0);
  CHECK_THAT(cut.out, Contains("2 chunks") && Contains("cut short"));
  CHECK(runTunnelslam("log info " + quoted(dir / "cut_fixed.mcap")).exit_code == 0);

  // Flip bytes inside the second chunk's compressed records.
  std::string corrupt = bytes;
  const auto inside = chunks[1].chunk_start_offset + chunks[1].chunk_length - 40;
  for (std::size_t k = 0; k < 8; ++k) corrupt[inside + k] = static_cast<char>(corrupt[inside + k] ^ 0x5A);
  tslam::test::writeFile(dir / "corrupt.mcap", corrupt);
  const auto fixed = runTunnelslam("log recover " + quoted(dir / "corrupt.mcap") + " -o " + quoted(dir / "fixed.mcap"));
  REQUIRE(fixed.exit_code == 0);
  CHECK_THAT(fixed.out, Contains("corrupt: ") &&
                            Contains("at offset " + std::to_string(chunks[1].chunk_start_offset)) &&
                            Contains(std::to_string(chunks.size() - 1) + " chunks"));
  const hal::log::McapReader recovered(dir / "fixed.mcap");
  const auto lost = original.readChunk(chunks[1]).size();
  CHECK(recovered.statistics().message_count == original.statistics().message_count - lost);
}

namespace {

// A short LIDAR survey of the room, the same for `sim --log`, `record` and `run`.
const char* kShortSurvey =
    "sim:\n  world: room\n  duration_s: 8\n  camera:\n    enabled: false\n"
    "log:\n  compression: lz4\n  chunk_size_bytes: 262144\n  min_free_space_mb: 0\n";

std::string trajectory(const std::filesystem::path& run) { return tslam::test::readFile(run / "trajectory_ggo.tum"); }

}  // namespace

TEST_CASE("the log section is part of the configuration and checked") {
  TempDir dir;
  const auto defaults = runTunnelslam("config --print-defaults");
  REQUIRE(defaults.exit_code == 0);
  CHECK_THAT(defaults.out, Contains("log:") && Contains("min_free_space_mb") && Contains("rotate_duration_s"));
  tslam::test::writeFile(dir / "bad.yaml", "log:\n  compression: brotli\n  flush_interval_s: 0\n");
  const auto bad = runTunnelslam("config --check " + quoted(dir / "bad.yaml"));
  CHECK(bad.exit_code != 0);
  CHECK_THAT(bad.out + bad.err, Contains("log.compression") && Contains("log.flush_interval_s"));
}

TEST_CASE("sim --log and record write a field log, run --replay is bit-identical run to run and to the live run") {
  TempDir dir;
  tslam::test::writeFile(dir / "survey.yaml", kShortSurvey);
  const std::string config = " --config " + quoted(dir / "survey.yaml");
  const auto sim =
      runTunnelslam("sim" + config + " --out " + quoted(dir / "sim") + " --log " + quoted(dir / "sim.mcap"));
  REQUIRE(sim.exit_code == 0);
  CHECK_THAT(sim.out, Contains("0 dropped"));
  const auto info = runTunnelslam("log info --json " + quoted(dir / "sim.mcap"));
  REQUIRE(info.exit_code == 0);
  const auto j = nlohmann::json::parse(info.out);
  CHECK(j["compression"] == "lz4");
  std::map<std::string, std::uint64_t> counts;
  for (const auto& c : j["channels"]) counts[c["topic"]] = c["messages"];
  CHECK(counts["/lidar_packets"] > 5000);  // 754 packets/s, raw
  CHECK(counts.count("/lidar") == 0);
  CHECK(counts["/imu"] > 1500);

  const auto record = runTunnelslam("record" + config + " --out " + quoted(dir / "rec"));
  REQUIRE(record.exit_code == 0);
  // The same streams (chunk boundaries follow the wall clock, so the bytes may differ).
  const auto recorded = runTunnelslam("log info --json " + quoted(dir / "rec" / "field_log.mcap"));
  REQUIRE(recorded.exit_code == 0);
  for (const auto& c : nlohmann::json::parse(recorded.out)["channels"]) CHECK(c["messages"] == counts[c["topic"]]);
  const auto imu_csv = [&](const std::filesystem::path& log) {
    return runTunnelslam("log export " + quoted(log) + " --channel imu").out;
  };
  CHECK(imu_csv(dir / "rec" / "field_log.mcap") == imu_csv(dir / "sim.mcap"));

  const std::string run = "run --quiet --no-export" + config;
  const auto live = runTunnelslam(run + " --out " + quoted(dir / "live"));
  REQUIRE(live.exit_code == 0);
  const auto replay1 = runTunnelslam(run + " --replay " + quoted(dir / "sim.mcap") + " --out " + quoted(dir / "r1"));
  REQUIRE(replay1.exit_code == 0);
  CHECK_THAT(replay1.out, Contains("survey replay:"));
  const auto replay2 = runTunnelslam(run + " --replay " + quoted(dir / "sim.mcap") + " --out " + quoted(dir / "r2"));
  REQUIRE(replay2.exit_code == 0);
  const std::string live_trajectory = trajectory(dir / "live");
  REQUIRE(std::count(live_trajectory.begin(), live_trajectory.end(), '\n') >= 3);
  CHECK(trajectory(dir / "r1") == trajectory(dir / "r2"));
  CHECK(trajectory(dir / "r1") == live_trajectory);
}

TEST_CASE("run records its streams when log.enabled, LIDAR as raw packets, and reports drops") {
  TempDir dir;
  tslam::test::writeFile(dir / "survey.yaml", std::string(kShortSurvey) + "  enabled: true\n  file_name: run.mcap\n");
  const auto run = runTunnelslam("run --quiet --no-export --config " + quoted(dir / "survey.yaml") + " --out " +
                                 quoted(dir / "live"));
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("field log: 1 file") && Contains(" dropped"));
  const hal::log::McapReader log(dir / "live" / "run.mcap");
  CHECK(log.channelByTopic("/lidar_packets") != nullptr);
  CHECK(log.channelByTopic("/lidar") == nullptr);
  // The run's results for viewers: a pose per keyframe, and the map at the end.
  const auto count = [&log](const char* topic) -> std::uint64_t {
    const auto* c = log.channelByTopic(topic);
    return c ? log.statistics().channel_message_counts.at(c->id) : 0;
  };
  const std::string ekf = tslam::test::readFile(dir / "live" / "trajectory_ekf.tum");
  const auto keyframes = static_cast<std::uint64_t>(std::count(ekf.begin(), ekf.end(), '\n')) - 1;  // # header
  REQUIRE(keyframes >= 3);
  CHECK(count("/pose/ekf") == keyframes);
  CHECK(count("/pose/optimised") == keyframes);
  CHECK(count("/tf") == keyframes);
  for (const char* topic : {"/trajectory/optimised", "/graph", "/map"}) CHECK(count(topic) == 1);
  hal::log::MessageCursor cursor(log, {log.channelByTopic("/map")->id});
  const auto map = hal::ros2::decodePointCloud2(cursor.next()->data);
  CHECK(map.header.frame_id == "world");
  CHECK(map.width > 100);
  const auto replay = runTunnelslam("run --quiet --no-export --config " + quoted(dir / "survey.yaml") + " --replay " +
                                    quoted(dir / "live" / "run.mcap") + " --out " + quoted(dir / "replay"));
  REQUIRE(replay.exit_code == 0);
  CHECK(trajectory(dir / "replay") == trajectory(dir / "live"));
}
