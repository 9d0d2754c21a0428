// A live stream behind its USB link: the bus (scripted here: the one
// boundary this machine cannot have, it has no USB bus) says when the
// device is removed and re-inserted; the device itself is the real Xsens
// driver on a pseudo-terminal. And the factory's wiring with real libusb.
#include <catch2/catch.hpp>
#include <thread>

#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/hal/devices/backends.hpp"
#include "tslam/hal/devices/usb_guard.hpp"
#include "tslam/hal/devices/xsens_imu.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

struct ScriptedBus final : UsbEnumerator {
  std::vector<UsbAttached> now;
  std::vector<UsbAttached> list() override { return now; }
};

// Writes samples [from, to) of a 1 s simulated IMU stream and reads them back.
std::size_t sendAndRead(DeviceStream& imu, tslam::test::PtyPair& pty, const std::vector<ImuSample>& truth,
                        std::size_t from, std::size_t to) {
  std::vector<std::uint8_t> bytes;
  for (std::size_t i = from; i < to; ++i) {
    const auto m = tslam::test::imuBytes(truth[i], static_cast<std::uint16_t>(i));
    bytes.insert(bytes.end(), m.begin(), m.end());
  }
  pty.write(bytes);
  std::size_t got = 0;
  for (int i = 0; i < 200 && got < to - from; ++i) got += imu.read(milliseconds(10)).status == ReadStatus::message;
  return got;
}

}  // namespace

TEST_CASE("a USB device removed and re-inserted is reported unplugged by its id, closed, and reopened") {
  sim::SimConfig c = tslam::test::smallSim(1.0, false, true, false);
  std::vector<ImuSample> truth;
  for (sim::Simulator s(c); auto m = s.next();)
    if (const auto* i = std::get_if<ImuSample>(&*m)) truth.push_back(*i);
  REQUIRE(truth.size() > 40);

  auto bus = std::make_shared<ScriptedBus>();
  const UsbAttached adapter{0x2639, 0x0300, 1, 4};
  bus->now = {adapter};
  tslam::test::TempDir dir;
  const auto link = dir / "ttyIMU";  // the udev by-id name
  auto pty = std::make_unique<tslam::test::PtyPair>();
  tslam::test::pointSymlink(link, pty->slavePath());
  XsensImuConfig config;
  config.port = link.string();
  config.baud = 921600;
  config.reconnect_interval = std::chrono::seconds(30);  // so that the reopen seen is the guard's
  UsbGuardedStream imu(asStream<ImuSample>("imu", std::make_unique<XsensImuDevice>(config)), bus,
                       {"imu", 0x2639, 0x0300}, milliseconds(0));
  imu.open();
  CHECK(sendAndRead(imu, *pty, truth, 0, 10) == 10);
  CHECK(imu.health().state == HealthState::ok);

  // Removed: off the bus, its tty gone with it.
  bus->now = {};
  pty->close();
  const auto lost = imu.read(milliseconds(20));
  CHECK(lost.status == ReadStatus::disconnected);
  CHECK(lost.reason == "imu (2639:0300) unplugged");
  CHECK(imu.health().state == HealthState::disconnected);
  CHECK(imu.health().reason == "imu (2639:0300) unplugged");
  // A tty at the old name is not the device while the bus does not list it.
  pty = std::make_unique<tslam::test::PtyPair>();
  tslam::test::pointSymlink(link, pty->slavePath());
  CHECK(imu.read(milliseconds(20)).reason == "imu (2639:0300) unplugged");

  // Re-inserted: reopened at once, the stream goes on.
  bus->now = {adapter};
  CHECK(imu.read(milliseconds(20)).status != ReadStatus::disconnected);
  CHECK(sendAndRead(imu, *pty, truth, 10, 30) == 20);
  CHECK(imu.health().state == HealthState::ok);
}

TEST_CASE(
    "backends.usb: ids and streams are checked, and with libusb a configured device absent from the bus says so") {
  BackendsConfig config;
  tslam::test::PtyPair pty;
  config.imu = "xsens";
  config.imu_serial.port = pty.slavePath();
  config.usb = {{"imu", "2639-0300"}};
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("backends.usb[0].id: '2639-0300' is not a USB vendor:product"));
  config.usb = {{"lidar", "2639:0300"}};
  CHECK_THROWS_WITH(makeDeviceSource(config), Contains("stream 'lidar' is not served by a live device"));
  config.usb = {{"imu", "2639:0300"}};
  if (!haveLibusb()) {
    CHECK_THROWS(makeDeviceSource(config));
    TSLAM_SKIP("built without libusb: only the error is checked");
  }
  std::unique_ptr<DeviceSource> source;
  try {
    source = makeDeviceSource(config);
  } catch (const DeviceError& e) {
    TSLAM_SKIP(std::string("libusb cannot start here: ") + e.what());
  }
  // This machine's buses (none, or a few devices) do not hold an Xsens MT.
  // Until its reader has tried to open it, the stream reads "not opened".
  std::string reason;
  for (int i = 0; i < 100 && (reason.empty() || reason == "not opened"); ++i) {
    for (const auto& h : source->health())
      if (h.stream == "imu" && h.health.state == HealthState::disconnected) reason = h.health.reason;
    std::this_thread::sleep_for(milliseconds(20));
  }
  CHECK(reason == "imu: imu (2639:0300) not found on any USB bus");
}
