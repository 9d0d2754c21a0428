// Replay of a simulated recording whose LIDAR is logged as raw packets
// serves exactly the messages of the live simulator in its scan mode: the
// same scans (decoded again from the same bytes), in the same order.
#include <catch2/catch.hpp>

#include "log_samples.hpp"
#include "test_support.hpp"
#include "tslam/hal/log/recorder.hpp"
#include "tslam/hal/log/replay_source.hpp"
#include "tslam/hal/sim/simulator.hpp"

using namespace tslam::hal;
using namespace tslam::hal::log;
using tslam::test::sameMessage;

namespace {

sim::SimConfig shortSurvey(const std::string& lidar_output) {
  sim::SimConfig config;
  config.world = "room";
  config.duration_s = 1.5;
  config.camera.enabled = false;
  config.lidar.output = lidar_output;
  return config;
}

std::vector<SensorMessage> drain(MessageSource& source) {
  std::vector<SensorMessage> out;
  while (auto m = source.next()) out.push_back(std::move(*m));
  return out;
}

}  // namespace

TEST_CASE("a packet log replays as the live simulator's scan stream, message for message") {
  tslam::test::TempDir dir;
  RecorderConfig config;
  config.min_free_space_mb = 0;
  config.wait_when_full = true;
  std::size_t packets = 0;
  {
    sim::Simulator recorded(shortSurvey("packets"));
    Recorder recorder(dir / "packets.mcap", config);
    while (auto m = recorded.next()) {
      packets += std::holds_alternative<LidarPacket>(*m);
      REQUIRE(recorder.record(std::move(*m)));
    }
    recorder.close();
    REQUIRE(recorder.stats().dropped == 0);
  }
  REQUIRE(packets > 1000);

  sim::Simulator live(shortSurvey("scans"));
  const std::vector<SensorMessage> expected = drain(live);
  ReplaySource replay(dir / "packets.mcap");
  const std::vector<SensorMessage> replayed = drain(replay);
  std::size_t scans = 0;
  for (const auto& m : expected) scans += std::holds_alternative<LidarScan>(m);
  REQUIRE(scans >= 10);
  REQUIRE(replayed.size() == expected.size());
  std::size_t first_difference = expected.size();
  for (std::size_t i = 0; i < expected.size() && first_difference == expected.size(); ++i)
    if (!sameMessage(replayed[i], expected[i])) first_difference = i;
  CHECK(first_difference == expected.size());

  SECTION("packets as recorded when asked") {
    ReplaySource raw(dir / "packets.mcap", ReplayConfig{false, 1.0, false});
    std::size_t raw_packets = 0;
    for (const auto& m : drain(raw)) raw_packets += std::holds_alternative<LidarPacket>(m);
    CHECK(raw_packets == packets);
  }
}
