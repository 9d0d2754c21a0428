// Every sensor through its real transport at once, chosen by name from the
// backends configuration: encoders on slcan and the IMU on ptys, the LIDAR
// on UDP loopback, all fed by one simulator run at real rate and merged by
// the DeviceSource; the merged stream must carry the simulator's data.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <thread>

#include "emulation.hpp"
#include "fake_slcan_adapter.hpp"
#include "live_feed.hpp"
#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/devices/backends.hpp"
#include "tslam/hal/devices/slcan.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using std::chrono::milliseconds;


TEST_CASE("all sensors through real transports (slcan pty, serial pty, UDP) merged from the configuration") {
  if (tslam::test::underEmulator()) TSLAM_SKIP("every sensor at real rate: the readers under qemu cannot keep up");
  sim::Simulator sim(tslam::test::smallSim(1.0, true, true, true));
  std::vector<SensorMessage> feed;
  while (auto m = sim.next()) feed.push_back(std::move(*m));

  tslam::test::PtyPair can_pty, imu_pty;
  BackendsConfig config;
  config.encoders = "slcan";
  config.imu = "xsens";
  config.lidar = "vlp16";
  config.can.slcan_port = can_pty.slavePath();
  config.imu_serial.port = imu_pty.slavePath();
  config.imu_serial.baud = 921600;
  config.vlp16.bind_address = "127.0.0.1";
  config.vlp16.port = tslam::test::freeUdpPort();
  std::unique_ptr<DeviceSource> source;
  {
    tslam::test::FakeSlcanAdapter adapter(can_pty);
    source = makeDeviceSource(config);
    for (int i = 0; i < 100 && !adapter.opened(); ++i) std::this_thread::sleep_for(milliseconds(10));
    REQUIRE(adapter.opened());
  }
  std::this_thread::sleep_for(milliseconds(50));  // the IMU and LIDAR readers open too

  std::thread robot([&] {
    const int udp = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in lidar{};
    lidar.sin_family = AF_INET;
    lidar.sin_port = htons(static_cast<std::uint16_t>(config.vlp16.port));
    lidar.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const auto start = std::chrono::steady_clock::now();
    std::uint16_t imu_counter = 0;
    for (const SensorMessage& m : feed) {
      std::this_thread::sleep_until(start + stampOf(m).time_since_epoch());
      if (const auto* e = std::get_if<EncoderTicks>(&m)) {
        std::string lines;
        for (const auto& f : tslam::test::encoderFrames(*e, 1)) lines += slcan::encodeFrame({f, false, false});
        can_pty.write(lines);
      } else if (const auto* s = std::get_if<ImuSample>(&m)) {
        imu_pty.write(tslam::test::imuBytes(*s, imu_counter++));
      } else if (const auto* p = std::get_if<LidarPacket>(&m)) {
        ::sendto(udp, p->bytes.data(), p->bytes.size(), 0, reinterpret_cast<const sockaddr*>(&lidar), sizeof lidar);
      }
    }
    ::close(udp);
  });

  std::vector<EncoderTicks> encoders;
  std::vector<ImuSample> imu;
  std::vector<LidarScan> scans;
  std::optional<Time> last;
  bool ordered = true;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(4);
  std::size_t imu_expected = 0, encoders_expected = 0;
  codec::vlp16::ScanAssembler reference;
  std::vector<LidarScan> reference_scans;
  for (const SensorMessage& m : feed) {
    imu_expected += std::holds_alternative<ImuSample>(m);
    encoders_expected += std::holds_alternative<EncoderTicks>(m);
    if (const auto* p = std::get_if<LidarPacket>(&m))
      if (auto scan = reference.add(*p)) reference_scans.push_back(*scan);
  }
  while (std::chrono::steady_clock::now() < give_up &&
         (imu.size() < imu_expected || scans.size() < reference_scans.size() || encoders.size() < encoders_expected)) {
    std::optional<SensorMessage> m = source->next();
    REQUIRE(m);
    if (last && stampOf(*m) < *last) ordered = false;
    last = stampOf(*m);
    if (auto* e = std::get_if<EncoderTicks>(&*m)) encoders.push_back(*e);
    if (auto* s = std::get_if<ImuSample>(&*m)) imu.push_back(*s);
    if (auto* l = std::get_if<LidarScan>(&*m)) scans.push_back(std::move(*l));
  }
  robot.join();
  CHECK(ordered);
  CHECK(imu.size() == imu_expected);
  CHECK(scans.size() == reference_scans.size());
  // Encoder samples of a robot at rest are identical; one bunched by a late reader may be taken for a duplicate.
  CHECK(encoders.size() >= encoders_expected - 3);
  const EncoderTicks& last_ticks = std::get<EncoderTicks>(*std::find_if(
      feed.rbegin(), feed.rend(), [](const SensorMessage& m) { return std::holds_alternative<EncoderTicks>(m); }));
  REQUIRE_FALSE(encoders.empty());
  CHECK(encoders.back().position_ticks == last_ticks.position_ticks);
  for (std::size_t s = 0; s < std::min(scans.size(), reference_scans.size()); ++s)
    CHECK(scans[s].points.size() == reference_scans[s].points.size());
  // One clock: the streams' stamps agree with the simulator's up to one common offset (a few ms of transport).
  const Duration imu_offset = imu.front().stamp - timeFromSeconds(0.0);
  const Duration scan_offset = scans.front().stamp - reference_scans.front().stamp;
  CHECK(std::abs(toSeconds(scan_offset - imu_offset)) < 0.02);
  for (const StreamHealth& h : source->health()) {
    INFO(h.stream << ": " << h.health.reason);
    CHECK(h.health.messages > 0);
    CHECK(h.health.state != HealthState::disconnected);
  }
}
