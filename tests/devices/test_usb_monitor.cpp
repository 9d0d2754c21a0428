// USB presence: plug/unplug transitions on a scripted bus, and the real
// libusb enumeration (no devices, or whatever this machine has).
#include <catch2/catch.hpp>
#include <filesystem>

#include "test_support.hpp"
#include "tslam/hal/devices/usb_monitor.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;

namespace {

struct ScriptedBus final : UsbEnumerator {
  std::vector<UsbAttached> now;
  bool broken = false;
  std::vector<UsbAttached> list() override {
    if (broken) throw DeviceError("usb: cannot list devices (scripted failure)");
    return now;
  }
};

}  // namespace

TEST_CASE("USB presence: first poll, unplug, replug, bus failure") {
  ScriptedBus bus;
  const UsbAttached camera{0x8086, 0x0b07, 2, 5}, adapter{0x0483, 0x5740, 1, 3};
  bus.now = {adapter};
  UsbPresenceMonitor monitor(bus, {{"camera", 0x8086, 0x0b07}, {"can", 0x0483, 0x5740}});
  CHECK(monitor.health()[0].health.reason == "camera (8086:0b07) not checked yet");
  auto first = monitor.poll(timeFromSeconds(1));
  REQUIRE(first.size() == 2);
  CHECK((first[0].name == "camera" && !first[0].present && first[1].present));
  CHECK(monitor.health()[0].health.reason == "camera (8086:0b07) not found on any USB bus");
  CHECK(monitor.health()[1].health.state == HealthState::ok);
  CHECK(monitor.health()[1].health.reason == "bus 1 address 3");

  bus.now = {adapter, camera};
  auto plugged = monitor.poll(timeFromSeconds(2));
  REQUIRE(plugged.size() == 1);
  CHECK((plugged[0].name == "camera" && plugged[0].present));
  CHECK(monitor.poll(timeFromSeconds(3)).empty());

  bus.now = {adapter};
  auto unplugged = monitor.poll(timeFromSeconds(4));
  REQUIRE(unplugged.size() == 1);
  CHECK(monitor.health()[0].health.state == HealthState::disconnected);
  CHECK(monitor.health()[0].health.reason == "camera (8086:0b07) unplugged");
  CHECK(monitor.health()[0].health.last_data == timeFromSeconds(3));
  CHECK(monitor.health()[0].stream == "usb:camera");

  bus.broken = true;
  monitor.poll(timeFromSeconds(5));
  CHECK_THAT(monitor.health()[1].health.reason, Contains("can (0483:5740) unknown") && Contains("scripted failure"));
}

TEST_CASE("libusb enumeration: the bus lists, an absent device reads as not found") {
  if (!haveLibusb()) {
    CHECK_THROWS_WITH(openLibusb(), Contains("without libusb"));
    TSLAM_SKIP("built without libusb: only the error path is checked");
  }
  std::unique_ptr<UsbEnumerator> bus;
  try {
    bus = openLibusb();
  } catch (const DeviceError& e) {
    TSLAM_SKIP(std::string("libusb cannot start here: ") + e.what());
  }
  const std::vector<UsbAttached> attached = bus->list();
  // Every device libusb lists is one the kernel shows in sysfs (none when there is no USB at all).
  std::size_t sysfs_devices = 0;
  if (std::filesystem::exists("/sys/bus/usb/devices"))
    for (const auto& entry : std::filesystem::directory_iterator("/sys/bus/usb/devices"))
      if (std::filesystem::exists(entry.path() / "idVendor")) ++sysfs_devices;
  CHECK(attached.size() == sysfs_devices);
  UsbPresenceMonitor monitor(*bus, {{"nothing", 0xFFFF, 0xFFFE}});
  monitor.poll(SensorClock::now());
  CHECK(monitor.health()[0].health.state == HealthState::disconnected);
  CHECK(monitor.health()[0].health.reason == "nothing (ffff:fffe) not found on any USB bus");
}
