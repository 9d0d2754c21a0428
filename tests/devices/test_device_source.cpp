// Live devices merged in stamp order, health per stream, devices chosen by
// name from the backends configuration.
#include <catch2/catch.hpp>
#include <deque>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "test_support.hpp"
#include "tslam/hal/devices/backends.hpp"
#include "tslam/hal/devices/device_source.hpp"
#include "tslam/hal/scripted_device.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

EncoderTicks ticks(double t) {
  EncoderTicks m;
  m.stamp = timeFromSeconds(t);
  m.wheel_count = 2;
  return m;
}

ImuSample imu(double t) {
  ImuSample m;
  m.stamp = timeFromSeconds(t);
  return m;
}

// A live device that delivers its pending messages, then waits out every timeout.
template <class Message>
struct QuietDevice final : Device<Message> {
  std::deque<Message> pending;
  std::string name() const override { return "quiet"; }
  void open() override {}
  ReadResult<Message> read(Duration timeout) override {
    if (pending.empty()) {
      std::this_thread::sleep_for(timeout);
      return {ReadStatus::timeout, std::nullopt, ""};
    }
    Message m = pending.front();
    pending.pop_front();
    return {ReadStatus::message, m, ""};
  }
  Health health() const override { return {HealthState::ok, "", std::nullopt, 0, 0}; }
  void close() override {}
};

}  // namespace

TEST_CASE("device source: streams merged in stamp order, a dead device passed over, health per stream") {
  auto encoders = std::make_unique<ScriptedDevice<EncoderTicks>>("enc", milliseconds(100));
  for (double t : {0.00, 0.02, 0.04, 0.06}) encoders->data(ticks(t));
  auto inertial = std::make_unique<ScriptedDevice<ImuSample>>("imu", milliseconds(100));
  for (int i = 0; i < 14; ++i) inertial->data(imu(0.005 * i));
  inertial->garbage("checksum");
  auto dead = std::make_unique<ScriptedDevice<LidarScan>>("lidar", milliseconds(100));
  dead->failOpenWith("no route to 192.168.1.201");

  std::vector<std::unique_ptr<DeviceStream>> streams;
  streams.push_back(asStream<EncoderTicks>("encoders", std::move(encoders)));
  streams.push_back(asStream<ImuSample>("imu", std::move(inertial)));
  streams.push_back(asStream<LidarScan>("lidar", std::move(dead)));
  DeviceSourceConfig config;
  config.max_latency = milliseconds(30);
  config.read_timeout = milliseconds(5);
  DeviceSource source(std::move(streams), config);

  std::vector<SensorMessage> out;
  const auto start = std::chrono::steady_clock::now();
  while (out.size() < 18) {
    auto m = source.next();
    REQUIRE(m);
    out.push_back(*m);
  }
  for (std::size_t i = 1; i < out.size(); ++i) CHECK(stampOf(out[i - 1]) <= stampOf(out[i]));
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(2));
  const auto health = source.health();
  REQUIRE(health.size() == 3);
  CHECK(health[0].stream == "encoders");
  CHECK(health[0].health.messages == 4);
  CHECK(health[1].health.garbage == 1);
  CHECK(health[2].health.state == HealthState::disconnected);
  CHECK_THAT(health[2].health.reason, Contains("no route to 192.168.1.201"));
  source.stop();
  CHECK_FALSE(source.next());
}

TEST_CASE("device source: finish() hands out what is queued, then ends") {
  auto live = std::make_unique<QuietDevice<ImuSample>>();
  live->pending = {imu(1.0), imu(1.1)};  // then quiet, never ended
  std::vector<std::unique_ptr<DeviceStream>> streams;
  streams.push_back(asStream<ImuSample>("imu", std::move(live)));
  streams.push_back(asStream<EncoderTicks>("encoders", std::make_unique<QuietDevice<EncoderTicks>>()));
  DeviceSource source(std::move(streams), {std::chrono::seconds(10), milliseconds(5), 100, milliseconds(50)});
  std::this_thread::sleep_for(milliseconds(50));
  source.finish();  // both messages are queued, held for the quiet stream
  std::size_t delivered = 0;
  while (source.next()) ++delivered;
  CHECK(delivered == 2);
}

TEST_CASE("device source: ends when every stream has ended, nothing dropped") {
  auto a = std::make_unique<ScriptedDevice<ImuSample>>("a", milliseconds(100));
  a->data(imu(1.0)).data(imu(2.0));
  auto b = std::make_unique<ScriptedDevice<EncoderTicks>>("b", milliseconds(100));
  b->data(ticks(1.5));
  std::vector<std::unique_ptr<DeviceStream>> streams;
  streams.push_back(asStream<ImuSample>("imu", std::move(a)));
  streams.push_back(asStream<EncoderTicks>("encoders", std::move(b)));
  DeviceSource source(std::move(streams), {milliseconds(20), milliseconds(5), 100, milliseconds(50)});
  std::vector<double> stamps;
  while (auto m = source.next()) stamps.push_back(toSeconds(stampOf(*m)));
  CHECK(stamps == std::vector<double>{1.0, 1.5, 2.0});
  CHECK(source.droppedLate() == 0);
}

TEST_CASE("backends by name: unknown, bad settings, and a TUM camera through the factory") {
  BackendsConfig config;
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("every stream is 'sim'"));
  config.lidar = "velodyne9000";
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("backends.lidar") && Contains("velodyne9000"));
  config.lidar = "sim";
  config.camera = "realsense";
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("backends.realsense: depth intrinsics have no focal length"));
  config.realsense.colour_format = "mjpeg";
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("backends.realsense.colour_format: 'mjpeg'"));
  config.camera = "tum";
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("backends.tum.folder"));
  config.encoders = "slcan";
  config.can.node_ids = {1, 300};
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("backends.can") && Contains("300"));
  config.encoders = "sim";

  tslam::test::TempDir dir;
  std::filesystem::create_directories(dir / "rgb");
  std::filesystem::create_directories(dir / "depth");
  std::string rgb_list, depth_list;
  for (int i = 0; i < 3; ++i) {
    cv::imwrite((dir / ("rgb/" + std::to_string(i) + ".png")).string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
    cv::imwrite((dir / ("depth/" + std::to_string(i) + ".png")).string(), cv::Mat(8, 8, CV_16UC1, cv::Scalar(5000)));
    rgb_list += std::to_string(100 + 0.1 * i) + " rgb/" + std::to_string(i) + ".png\n";
    depth_list += std::to_string(100 + 0.1 * i) + " depth/" + std::to_string(i) + ".png\n";
  }
  tslam::test::writeFile(dir / "rgb.txt", rgb_list);
  tslam::test::writeFile(dir / "depth.txt", depth_list);
  config.tum.folder = dir.path().string();
  config.tum.paced = false;
  auto source = makeDeviceSource(config);
  std::size_t frames = 0;
  while (auto m = source->next()) frames += std::holds_alternative<RgbdFrame>(*m) ? 1 : 0;
  CHECK(frames == 3);
  CHECK(source->health().at(0).stream == "camera");
  CHECK(usesDevices(config));
  CHECK_FALSE(usesDevices(BackendsConfig{}));
}
