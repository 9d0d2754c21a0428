// A short survey with every sensor coming through its real transport
// (encoders on slcan and the IMU on ptys, the LIDAR over UDP loopback, fed
// by the simulator at real rate) gives the in-process simulator's result
// within tolerance.
#include <catch2/catch.hpp>
#include <thread>

#include "fake_slcan_adapter.hpp"
#include "live_feed.hpp"
#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/hal/devices/backends.hpp"
#include "tslam/hal/devices/slcan.hpp"

using namespace tslam;
using namespace tslam::hal;
using std::chrono::milliseconds;
using tslam::test::driveRobot;
using tslam::test::freeUdpPort;

TEST_CASE("a short survey over real transports matches the in-process simulator") {
  app::Config config;
  config.sim = tslam::test::smallSim(8.0, true, true, true);
  config.sim.lidar.output = "scans";
  config.sim.ring.door_spacing_m = 0;  // no doors: both runs see the same inputs
  tslam::test::TempDir dir;
  app::SurveyOptions options;
  options.out_dir = dir / "sim";
  const app::SurveySummary reference = app::runSimulatedSurvey(config, options);
  REQUIRE(reference.error);

  sim::SimConfig packets = config.sim;
  packets.lidar.output = "packets";
  sim::Simulator robot(packets);
  std::vector<SensorMessage> feed;
  while (auto m = robot.next()) feed.push_back(std::move(*m));

  tslam::test::PtyPair can_pty, imu_pty;
  config.backends.encoders = "slcan";
  config.backends.imu = "xsens";
  config.backends.lidar = "vlp16";
  config.backends.can.slcan_port = can_pty.slavePath();
  config.backends.imu_serial.port = imu_pty.slavePath();
  config.backends.vlp16.bind_address = "127.0.0.1";
  config.backends.vlp16.port = freeUdpPort();
  std::unique_ptr<devices::DeviceSource> source;
  {
    tslam::test::FakeSlcanAdapter adapter(can_pty);
    source = devices::makeDeviceSource(config.backends);
    for (int i = 0; i < 100 && !adapter.opened(); ++i) std::this_thread::sleep_for(milliseconds(10));
    REQUIRE(adapter.opened());
  }
  std::this_thread::sleep_for(milliseconds(50));
  const auto start = std::chrono::steady_clock::now();
  const Time t0 = SensorClock::now();  // the robot's time zero on the host clock
  std::thread drive([&] {
    driveRobot(feed, can_pty, imu_pty, config.backends.vlp16.port, start);
    std::this_thread::sleep_for(milliseconds(300));
    source->finish();
  });
  app::SurveyInput input;
  input.name = "live";
  input.source = source.get();
  input.site = app::SiteInfo{};
  input.site->T_world_start = robot.T_world_robot(Time{});
  input.expected_duration_s = 8.0;
  input.ground_truth = [&](Time t) { return robot.T_world_robot(Time{} + (t - t0)); };
  options.out_dir = dir / "live";
  const app::SurveySummary live = app::runSurvey(config, input, options);
  drive.join();
  INFO("in-process:\n" << app::formatSummary(reference) << "\nreal transports:\n" << app::formatSummary(live));
  REQUIRE(live.error);
  CHECK(live.distance_m == Approx(reference.distance_m).epsilon(0.05));
  CHECK(std::abs(static_cast<double>(live.keyframes) - static_cast<double>(reference.keyframes)) <= 2);
  // Measured here (8 s, 8.4 m): rms ekf 0.135 / 0.143 m, sms 0.122 / 0.136 m,
  // ggo 0.128 / 0.136 m (in-process / real transports). The encoders are
  // stamped on arrival, so their timing jitters by the transport's latency.
  for (const auto& [stage, error] : *reference.error) {
    REQUIRE(live.error->count(stage) == 1);
    CHECK(std::abs(live.error->at(stage).rms_m - error.rms_m) <= 0.2);
  }
  for (const StreamHealth& h : live.health) CHECK(h.health.messages > 0);
}
