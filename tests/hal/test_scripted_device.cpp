#include <catch2/catch.hpp>

#include "tslam/hal/scripted_device.hpp"

using namespace tslam::hal;
using namespace std::chrono_literals;

namespace {
ImuSample imuAt(double t) {
  ImuSample s;
  s.stamp = timeFromSeconds(t);
  return s;
}
}  // namespace

TEST_CASE("a scripted device delivers its data in order, then ends") {
  ScriptedDevice<ImuSample> imu("imu", 100ms);
  imu.data(imuAt(1.0)).data(imuAt(1.01));
  imu.open();
  auto a = imu.read(50ms);
  REQUIRE(a.status == ReadStatus::message);
  CHECK(a.message->stamp == timeFromSeconds(1.0));
  CHECK(imu.read(50ms).message->stamp == timeFromSeconds(1.01));
  CHECK(imu.read(50ms).status == ReadStatus::end_of_stream);
  CHECK(imu.health().messages == 2);
  CHECK(imu.health().state == HealthState::ok);
}

TEST_CASE("silence longer than the stale timeout makes the device stale, data makes it ok again") {
  ScriptedDevice<ImuSample> imu("imu", 100ms);
  imu.data(imuAt(1.0)).silence(500ms).data(imuAt(1.5));
  imu.open();
  REQUIRE(imu.read(200ms).status == ReadStatus::message);
  const auto quiet = imu.read(200ms);
  CHECK(quiet.status == ReadStatus::timeout);
  CHECK(imu.health().state == HealthState::stale);
  CHECK_THAT(imu.health().reason, Catch::Contains("no data for 0.5"));
  REQUIRE(imu.read(200ms).status == ReadStatus::message);
  CHECK(imu.health().state == HealthState::ok);
}

TEST_CASE("a disconnect is reported with its reason and data sent while unplugged is lost") {
  ScriptedDevice<ImuSample> imu("imu", 1s);
  imu.data(imuAt(1.0)).disconnect("cable pulled").data(imuAt(1.1)).reconnect().data(imuAt(1.2));
  imu.open();
  REQUIRE(imu.read(1s).status == ReadStatus::message);
  const auto gone = imu.read(1s);
  CHECK(gone.status == ReadStatus::disconnected);
  CHECK_THAT(gone.reason, Catch::Contains("cable pulled"));
  CHECK(imu.health().state == HealthState::disconnected);
  const auto back = imu.read(1s);
  REQUIRE(back.status == ReadStatus::message);
  CHECK(back.message->stamp == timeFromSeconds(1.2));
  CHECK(imu.health().state == HealthState::ok);
}

TEST_CASE("garbage is counted and skipped, never delivered") {
  ScriptedDevice<ImuSample> imu("imu", 1s);
  imu.garbage("bad checksum").garbage("short packet").data(imuAt(2.0));
  imu.open();
  const auto r = imu.read(1s);
  REQUIRE(r.status == ReadStatus::message);
  CHECK(r.message->stamp == timeFromSeconds(2.0));
  CHECK(imu.health().garbage == 2);
}

TEST_CASE("a device that cannot be opened throws a DeviceError naming it") {
  ScriptedDevice<LidarScan> lidar("front lidar", 1s);
  lidar.failOpenWith("no such interface");
  CHECK_THROWS_WITH(lidar.open(), Catch::Contains("front lidar") && Catch::Contains("no such interface"));
  CHECK(lidar.read(1s).status == ReadStatus::disconnected);
  CHECK(lidar.health().state == HealthState::disconnected);
}

TEST_CASE("pump delivers every message and reports the other outcomes") {
  ScriptedDevice<ImuSample> imu("imu", 1s);
  imu.data(imuAt(1)).silence(2s).data(imuAt(3)).garbage("x").data(imuAt(4));
  imu.open();
  int timeouts = 0;
  std::vector<double> stamps;
  const auto n = pump(
      imu, 1s,
      [&](const ImuSample& s) {
        stamps.push_back(toSeconds(s.stamp));
        return true;
      },
      [&](const ReadResult<ImuSample>& r) { timeouts += r.status == ReadStatus::timeout; });
  CHECK(n == 3);
  CHECK(stamps == std::vector<double>{1, 3, 4});
  CHECK(timeouts == 1);
}
