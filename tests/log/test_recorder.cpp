// The Recorder (queue, drops, rotation, disk space) and the replay backend.
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "log_samples.hpp"
#include "test_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/recorder.hpp"
#include "tslam/hal/log/replay_source.hpp"

using namespace tslam::hal;
using namespace tslam::hal::log;
using tslam::test::everyMessageType;
using tslam::test::sameMessage;

namespace {

RecorderConfig testConfig() {
  RecorderConfig config;
  config.min_free_space_mb = 0;
  config.chunk_size_bytes = 32 * 1024;
  return config;
}

std::vector<SensorMessage> replayAll(const std::filesystem::path& path, ReplayConfig config = {}) {
  ReplaySource source(path, config);
  std::vector<SensorMessage> out;
  while (auto m = source.next()) out.push_back(std::move(*m));
  return out;
}

// The messages in stamp order, ties in recording order (what replay promises).
std::vector<SensorMessage> stampOrder(std::vector<SensorMessage> messages) {
  std::stable_sort(messages.begin(), messages.end(),
                   [](const SensorMessage& a, const SensorMessage& b) { return stampOf(a) < stampOf(b); });
  return messages;
}

}  // namespace

TEST_CASE("every message type goes through the recorder and back out of replay unchanged") {
  tslam::test::TempDir dir;
  std::vector<SensorMessage> recorded;
  {
    Recorder recorder(dir / "run.mcap", testConfig());
    for (int i = 0; i < 30; ++i)
      for (SensorMessage& m : everyMessageType(i)) {
        recorded.push_back(m);
        REQUIRE(recorder.record(std::move(m)));
      }
    recorder.close();
    const RecorderStats stats = recorder.stats();
    CHECK(stats.written == recorded.size());
    CHECK(stats.dropped == 0);
    CHECK_FALSE(stats.stopped);
    REQUIRE(stats.files.size() == 1);
    CHECK(stats.bytes == std::filesystem::file_size(stats.files[0]));
  }
  const auto replayed = replayAll(dir / "run.mcap");
  const auto expected = stampOrder(recorded);
  REQUIRE(replayed.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) REQUIRE(sameMessage(replayed[i], expected[i]));

  ReplaySource source(dir / "run.mcap");
  while (source.next()) {
  }
  const auto health = source.health();
  REQUIRE(health.size() == kSensorKinds);
  for (const StreamHealth& h : health) {
    CHECK(h.health.messages == 30);
    CHECK(h.health.reason == "end of log");
  }
}

TEST_CASE("replay is bit-identical run to run and in stamp order") {
  tslam::test::TempDir dir;
  {
    Recorder recorder(dir / "run.mcap", testConfig());
    // Streams arrive out of stamp order relative to each other, as live devices do.
    for (int i = 0; i < 400; ++i) {
      recorder.record(tslam::test::samplePacket(i));
      if (i % 2 == 0) recorder.record(tslam::test::sampleImu(i / 2));
      if (i % 40 == 0)
        for (auto& m : everyMessageType(i / 40)) recorder.record(std::move(m));
    }
  }
  const auto first = replayAll(dir / "run.mcap");
  const auto second = replayAll(dir / "run.mcap");
  REQUIRE(first.size() == 400 + 200 + 10 * kSensorKinds);
  REQUIRE(second.size() == first.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    REQUIRE(sameMessage(first[i], second[i]));
    if (i > 0) REQUIRE(stampOf(first[i - 1]) <= stampOf(first[i]));
  }
}

TEST_CASE("paced replay follows the log's clock") {
  tslam::test::TempDir dir;
  {
    Recorder recorder(dir / "run.mcap", testConfig());
    for (int i = 0; i <= 20; ++i) recorder.record(tslam::test::sampleImu(i * 10));  // 50 ms apart: 1 s of log
  }
  const auto start = std::chrono::steady_clock::now();
  const auto messages = replayAll(dir / "run.mcap", {true, 4.0});
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(messages.size() == 21);
  CHECK(elapsed >= 0.24);  // 1 s of log at 4x: at least 0.25 s, never faster
}

TEST_CASE("a full queue drops messages, counts them and leaves sequence gaps in the file") {
  tslam::test::TempDir dir;
  RecorderConfig config = testConfig();
  config.queue_max_messages = 2;
  std::uint64_t refused = 0;
  const int pushed = 400;
  RecorderStats stats;
  {
    Recorder recorder(dir / "run.mcap", config);
    LidarScan big{Time{}, std::vector<LidarPoint>(20000)};
    for (int i = 0; i < pushed; ++i) {
      big.stamp = timeFromNanoseconds(i * 100'000'000LL);
      if (!recorder.record(big)) ++refused;
    }
    recorder.close();
    stats = recorder.stats();
  }
  CHECK(refused > 0);
  CHECK(stats.dropped == refused);
  CHECK(stats.channels[2].dropped == refused);
  CHECK(stats.written + stats.dropped == pushed);
  CHECK(stats.queue_high_water <= 2);

  const McapReader reader(dir / "run.mcap");
  CHECK(reader.statistics().message_count == stats.written);
  std::uint64_t gaps = 0, expected_sequence = 0, last = 0;
  MessageCursor cursor(reader);
  while (auto m = cursor.next()) {
    gaps += m->sequence - expected_sequence;
    expected_sequence = m->sequence + 1;
    last = m->sequence;
  }
  gaps += (pushed - 1) - last;  // drops after the last written message
  CHECK(gaps == refused);
  REQUIRE(reader.metadata().size() == 1);
  CHECK(reader.metadata()[0].entries.at("dropped /lidar") == std::to_string(refused));
}

TEST_CASE("recording below the free-space threshold stops cleanly with a clear message") {
  tslam::test::TempDir dir;
  RecorderConfig config = testConfig();
  config.min_free_space_mb = 1e12;  // more than any disk
  Recorder recorder(dir / "run.mcap", config);
  CHECK_FALSE(recorder.record(tslam::test::sampleImu(1)));
  const RecorderStats stats = recorder.stats();
  CHECK(stats.stopped);
  CHECK_THAT(stats.stop_reason, Catch::Contains("min_free_space_mb") && Catch::Contains("MB free"));
  CHECK(stats.dropped == 1);
  recorder.close();
  const McapReader reader(dir / "run.mcap");  // complete, with its summary
  CHECK(reader.statistics().message_count == 0);
  CHECK(reader.metadata().at(0).entries.at("stop_reason") == stats.stop_reason);
}

TEST_CASE("files rotate by message-time duration and by size, each complete") {
  tslam::test::TempDir dir;
  SECTION("duration") {
    RecorderConfig config = testConfig();
    config.rotate_duration_s = 1.0;
    Recorder recorder(dir / "run.mcap", config);
    for (int i = 0; i < 1000; ++i) recorder.record(tslam::test::sampleImu(i));  // 5 ms apart: 5 s
    recorder.close();
    const auto stats = recorder.stats();
    REQUIRE(stats.files.size() == 5);
    CHECK(stats.files[1].filename() == "run_001.mcap");
    std::uint64_t total = 0;
    for (const auto& f : stats.files) {
      const McapReader reader(f);
      total += reader.statistics().message_count;
      CHECK(reader.statistics().message_end_time - reader.statistics().message_start_time < 1'000'000'000ULL);
    }
    CHECK(total == 1000);
  }
  SECTION("size") {
    RecorderConfig config = testConfig();
    config.rotate_size_mb = 0.25;
    config.compression = Compression::none;
    Recorder recorder(dir / "run.mcap", config);
    for (int i = 0; i < 1000; ++i) recorder.record(tslam::test::samplePacket(i));  // 1.2 MB
    recorder.close();
    const auto stats = recorder.stats();
    CHECK(stats.files.size() >= 4);
    std::uint64_t total = 0;
    for (const auto& f : stats.files) {
      total += McapReader(f).statistics().message_count;
      CHECK(std::filesystem::file_size(f) < 400 * 1024);
    }
    CHECK(total == 1000);
  }
}

TEST_CASE("JSON channels for poses and health are recorded with their schema and skipped by replay") {
  tslam::test::TempDir dir;
  {
    Recorder recorder(dir / "run.mcap", testConfig());
    const auto poses = recorder.addChannel(poseChannelSpec("/poses/ekf"));
    const auto health = recorder.addChannel(healthChannelSpec());
    Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
    T_world_robot.translation().x() = 2.5;
    CHECK(
        recorder.record(poses, timeFromSeconds(1.0), poseJson(timeFromSeconds(1.0), T_world_robot, "world", "robot")));
    CHECK(recorder.record(health, timeFromSeconds(1.0),
                          healthJson(timeFromSeconds(1.0), {{"imu", {HealthState::ok, "", {}, 10, 0}}})));
    CHECK(recorder.record(tslam::test::sampleImu(1)));
    CHECK_FALSE(recorder.record(99, Time{}, "{}"));  // no such channel
  }
  const McapReader reader(dir / "run.mcap");
  const Channel* poses = reader.channelByTopic("/poses/ekf");
  REQUIRE(poses);
  CHECK(poses->message_encoding == "json");
  CHECK(reader.schemas().at(poses->schema_id).encoding == "jsonschema");
  CHECK_THAT(reader.schemas().at(poses->schema_id).data, Catch::Contains("child_frame_id"));
  MessageCursor cursor(reader, {poses->id});
  const auto m = cursor.next();
  REQUIRE(m);
  CHECK_THAT(std::string(m->data.begin(), m->data.end()), Catch::Contains("\"x\":2.5"));
  CHECK(replayAll(dir / "run.mcap").size() == 1);
}
