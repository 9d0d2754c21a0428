// Wheel encoders on CAN: slcan codec, the cycle logic, the serial-line
// adapter end to end through a pseudo-terminal fed with the simulator's
// frames, and the SocketCAN transport (error here, vcan where available).
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cerrno>
#include <cstdlib>
#include <thread>

#include "fake_slcan_adapter.hpp"
#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/hal/devices/can_encoders.hpp"
#include "tslam/hal/devices/slcan.hpp"
#include "tslam/hal/devices/socketcan.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

codec::CanFrame pdoFrame(int node, std::int32_t position) {
  codec::WheelPdo pdo;
  pdo.node_id = static_cast<std::uint8_t>(node);
  pdo.position_ticks = position;
  return codec::encodeWheelPdo(pdo);
}

std::string slcanLine(const codec::CanFrame& frame) { return slcan::encodeFrame({frame, false, false}); }

}  // namespace

TEST_CASE("slcan frames encode and decode, bad lines are refused with a reason") {
  slcan::SlcanFrame f{pdoFrame(3, -5), false, false};
  const std::string line = slcan::encodeFrame(f);
  CHECK(line == "t1838FBFFFFFF00000000\r");
  const auto back = slcan::decodeFrame(line.substr(0, line.size() - 1));
  REQUIRE(back);
  CHECK(back->frame.id == 0x183);
  CHECK(back->frame.data == f.frame.data);

  slcan::SlcanFrame ext{{0x1ABCDEF0, 2, {0x12, 0x34}}, true, false};
  CHECK(slcan::encodeFrame(ext) == "T1ABCDEF021234\r");
  const auto ext_back = slcan::decodeFrame("T1ABCDEF021234");
  REQUIRE(ext_back);
  CHECK(ext_back->extended_id);
  CHECK(ext_back->frame.id == 0x1ABCDEF0);

  const auto rtr = slcan::decodeFrame("r1818");
  REQUIRE(rtr);
  CHECK(rtr->remote_request);
  CHECK(rtr->frame.dlc == 8);
  CHECK(slcan::decodeFrame("t18121234ABCD"));  // with the adapter's timestamp

  CHECK_THAT(slcan::decodeFrame("t1819").error(), Contains("bad DLC"));
  CHECK_THAT(slcan::decodeFrame("t18121").error(), Contains("expected 4"));
  CHECK_THAT(slcan::decodeFrame("t8001").error(), Contains("bad identifier"));
  CHECK_THAT(slcan::decodeFrame("t1812XY34").error(), Contains("bad data byte"));
  CHECK_THAT(slcan::decodeFrame("x123").error(), Contains("not a frame"));
  CHECK(slcan::bitrateCommand(500000) == "S6\r");
  CHECK_FALSE(slcan::bitrateCommand(333000));
}

TEST_CASE("slcan line splitter: acknowledgements, errors, lines split across reads") {
  slcan::LineSplitter s;
  const std::string bytes = "\rt1230\r\a" + std::string(100, 'x') + "\rt12";
  s.feed(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  CHECK(s.next()->kind == slcan::LineSplitter::Item::Kind::ack);
  CHECK(s.next()->line == "t1230");
  CHECK(s.next()->kind == slcan::LineSplitter::Item::Kind::error);
  CHECK(s.next()->kind == slcan::LineSplitter::Item::Kind::ack);  // the overlong line is dropped, counted
  CHECK(s.overlongLines() == 1);
  CHECK_FALSE(s.next());
  const std::string rest = "1\r";
  s.feed(std::span(reinterpret_cast<const std::uint8_t*>(rest.data()), rest.size()));
  CHECK(s.next()->line == "t121");
}

TEST_CASE("wheel cycles: wrap-around, duplicates, missed cycles, foreign and malformed frames") {
  WheelCycleAssembler a({1, 2}, milliseconds(5));
  Time t = timeFromSeconds(1.0);
  const auto nextCycle = [&] { t += milliseconds(20); };
  const std::int32_t near_max = std::numeric_limits<std::int32_t>::max() - 10;
  CHECK_FALSE(a.add(pdoFrame(1, near_max), false, t));
  auto first = a.add(pdoFrame(2, -100), false, t + milliseconds(1));
  REQUIRE(first);
  CHECK(first->wheel_count == 2);
  CHECK(first->stamp == t + milliseconds(1));
  CHECK(first->position_ticks[0] == near_max);
  CHECK(first->position_ticks[1] == -100);
  CHECK_FALSE(a.add(pdoFrame(2, -100), false, t + milliseconds(2)));  // duplicate of the last frame
  CHECK(a.stats().duplicates == 1);

  // Node 1 wraps past INT32_MAX: the count keeps growing.
  nextCycle();
  CHECK_FALSE(a.add(pdoFrame(1, std::numeric_limits<std::int32_t>::min() + 9), false, t));
  CHECK_FALSE(a.add(pdoFrame(1, std::numeric_limits<std::int32_t>::min() + 9), false, t));  // duplicate
  auto wrapped = a.add(pdoFrame(2, -90), false, t);
  REQUIRE(wrapped);
  CHECK(wrapped->position_ticks[0] == std::int64_t{near_max} + 20);
  CHECK(a.stats().duplicates == 2);

  // Node 2's frame of the next cycle is lost.
  nextCycle();
  CHECK_FALSE(a.add(pdoFrame(1, std::numeric_limits<std::int32_t>::min() + 20), false, t));
  nextCycle();
  CHECK_FALSE(a.add(pdoFrame(1, std::numeric_limits<std::int32_t>::min() + 30), false, t));
  CHECK(a.stats().missed_cycles == 1);
  auto after_loss = a.add(pdoFrame(2, -80), false, t);
  REQUIRE(after_loss);
  CHECK(after_loss->position_ticks[0] == std::int64_t{near_max} + 41);

  // Node 1's frame is lost, node 2 then reports in a cycle of its own: no mixed cycle.
  nextCycle();
  CHECK_FALSE(a.add(pdoFrame(2, -70), false, t));
  nextCycle();
  CHECK_FALSE(a.add(pdoFrame(1, std::numeric_limits<std::int32_t>::min() + 50), false, t));
  CHECK(a.stats().missed_cycles == 2);
  auto realigned = a.add(pdoFrame(2, -60), false, t);
  REQUIRE(realigned);
  CHECK(realigned->position_ticks[1] == -60);

  CHECK_FALSE(a.add(pdoFrame(9, 0), false, t));
  CHECK(a.stats().foreign_frames == 1);
  codec::CanFrame short_frame = pdoFrame(1, 0);
  short_frame.dlc = 4;
  CHECK_FALSE(a.add(short_frame, false, t));
  CHECK_FALSE(a.add(pdoFrame(1, 0), true, t));
  CHECK(a.stats().malformed == 2);
  CHECK_THROWS_WITH(WheelCycleAssembler({1, 200}, milliseconds(5)), Contains("node id 200"));
}

TEST_CASE("slcan adapter through a pty: simulator frames, noise, stale node, unplug and replug") {
  tslam::test::TempDir dir;
  const auto link = dir / "ttyCAN";
  auto pty = std::make_unique<tslam::test::PtyPair>();
  tslam::test::pointSymlink(link, pty->slavePath());

  sim::Simulator sim(tslam::test::smallSim(1.0, true, false, false));
  std::vector<EncoderTicks> truth;
  while (auto m = sim.next()) truth.push_back(std::get<EncoderTicks>(*m));
  REQUIRE(truth.size() == 51);

  CanEncoderConfig config;
  config.node_ids = {1, 2, 3, 4};
  config.stale_timeout = milliseconds(150);
  config.reconnect_interval = milliseconds(20);
  CanEncoderDevice device(std::make_unique<slcan::SlcanBus>(slcan::SlcanConfig{link.string(), 115200, 500000}), config);
  {
    tslam::test::FakeSlcanAdapter adapter(*pty);
    device.open();
    CHECK(adapter.commands() == "C;S6;O;");
  }
  // The drives' frames as the adapter prints them, one cycle every 20 ms,
  // with noise on the line: a duplicated frame, another node's frame, a
  // garbled line. (Samples of a robot at rest are identical, and identical
  // frames bunched by a late reader look like duplicates: only moving ones.)
  std::vector<EncoderTicks> moving;
  for (std::size_t i = 1; i < truth.size(); ++i)
    if (truth[i].position_ticks != truth[i - 1].position_ticks) moving.push_back(truth[i]);
  REQUIRE(moving.size() > 30);
  std::thread drives([&] {
    for (std::size_t i = 0; i < moving.size(); ++i) {
      std::string cycle;
      for (const codec::CanFrame& f : tslam::test::encoderFrames(moving[i], 1)) cycle += slcanLine(f);
      if (i == 10) cycle += slcanLine(tslam::test::encoderFrames(moving[i], 1)[3]);
      if (i == 20) cycle += slcanLine(pdoFrame(40, 7)) + "t1G38\r";
      pty->write(cycle);
      std::this_thread::sleep_for(milliseconds(20));
    }
  });
  std::vector<EncoderTicks> got;
  while (got.size() < moving.size()) {
    auto r = device.read(milliseconds(500));
    if (r.status != ReadStatus::message) break;
    got.push_back(*r.message);
  }
  drives.join();
  REQUIRE(got.size() == moving.size());
  truth = moving;
  for (std::size_t i = 0; i < truth.size(); ++i) CHECK(got[i].position_ticks == truth[i].position_ticks);
  CHECK(device.stats().duplicates == 1);
  CHECK(device.stats().foreign_frames == 1);
  CHECK(device.stats().malformed == 0);
  CHECK(device.health().garbage == 2);  // the duplicate and the garbled line
  CHECK(device.health().state == HealthState::ok);

  // Node 3 goes quiet: the device reports it stale, naming the node.
  std::string without_node3;
  for (const codec::CanFrame& f : tslam::test::encoderFrames(truth.back(), 1))
    if (f.id != 0x183) without_node3 += slcanLine(f);
  pty->write(without_node3);
  CHECK(device.read(milliseconds(250)).status == ReadStatus::timeout);
  CHECK(device.health().state == HealthState::stale);
  CHECK_THAT(device.health().reason, Contains("drive node 3 silent"));

  // Unplugged: the tty hangs up.
  pty->close();
  auto lost = device.read(milliseconds(200));
  CHECK(lost.status == ReadStatus::disconnected);
  CHECK(device.health().state == HealthState::disconnected);
  // Plugged back in (a new pty behind the same by-id name).
  pty = std::make_unique<tslam::test::PtyPair>();
  tslam::test::pointSymlink(link, pty->slavePath());
  {
    tslam::test::FakeSlcanAdapter adapter(*pty);
    std::this_thread::sleep_for(milliseconds(30));
    CHECK(device.read(milliseconds(50)).status != ReadStatus::message);  // reopens, nothing sent yet
    CHECK(adapter.opened());
  }
  std::string again;
  for (const codec::CanFrame& f : tslam::test::encoderFrames(truth.back(), 1)) again += slcanLine(f);
  pty->write(again);
  auto back = device.read(milliseconds(500));
  REQUIRE(back.status == ReadStatus::message);
  CHECK(back.message->position_ticks == truth.back().position_ticks);
  CHECK(device.health().state == HealthState::ok);
  CHECK(device.stats().reconnects == 1);
  device.close();
}

TEST_CASE("slcan adapter that refuses the bit rate or does not answer: clear errors") {
  tslam::test::PtyPair pty;
  {
    tslam::test::FakeSlcanAdapter adapter(pty, "S4");
    slcan::SlcanBus bus({pty.slavePath(), 115200, 125000, milliseconds(300)});
    CHECK_THROWS_WITH(bus.open(), Contains("refused 'S4'"));
  }
  slcan::SlcanBus silent({pty.slavePath(), 115200, 125000, milliseconds(100)});
  CHECK_THROWS_WITH(silent.open(), Contains("no answer to 'S4'"));
  slcan::SlcanBus missing({"/nonexistent/ttyACM9", 115200, 500000});
  CHECK_THROWS_WITH(missing.open(), Contains("/nonexistent/ttyACM9") && Contains("No such file"));
  CHECK_THROWS_WITH(slcan::SlcanBus({"x", 115200, 333000}), Contains("333000"));
}

TEST_CASE("SocketCAN without kernel CAN support is a clear error") {
  const int probe = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  const int error = errno;
  if (probe >= 0) ::close(probe);
  SocketCanBus bus({"tslamcan9", {}});
  if (probe < 0 && error == EAFNOSUPPORT) {
    CHECK_THROWS_WITH(bus.open(), Contains("socketcan tslamcan9") && Contains("no CAN support") && Contains("slcan"));
  } else {
    CHECK_THROWS_WITH(bus.open(), Contains("no such interface"));  // the kernel has CAN: the name is wrong
  }
}

TEST_CASE("SocketCAN on a virtual CAN interface: filters and kernel timestamps") {
  const int probe = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  if (probe < 0) TSLAM_SKIP("SocketCAN: the kernel has no CAN support (socket(PF_CAN) fails), no vcan here");
  ::close(probe);
  const bool have_vcan = std::system("ip link show vcan0 >/dev/null 2>&1") == 0 ||
                         std::system("ip link add dev vcan0 type vcan >/dev/null 2>&1 && ip link set vcan0 up") == 0;
  if (!have_vcan) TSLAM_SKIP("SocketCAN: cannot create vcan0 (needs the vcan module and CAP_NET_ADMIN)");
  SocketCanBus sender({"vcan0", {}});
  SocketCanBus encoders({"vcan0", {{0x180, 0x780}}});  // TPDO1 range only
  sender.open();
  encoders.open();
  std::string reason;
  REQUIRE(sender.write(pdoFrame(5, 0), false, reason));
  REQUIRE(sender.write({0x601, 8, {}}, false, reason));  // an SDO: filtered out
  REQUIRE(sender.write(pdoFrame(6, 42), false, reason));
  const Time before = SensorClock::now();
  auto a = encoders.read(milliseconds(200));
  auto b = encoders.read(milliseconds(200));
  REQUIRE(a.status == CanRead::Status::frame);
  REQUIRE(b.status == CanRead::Status::frame);
  CHECK(a.frame.id == 0x185);
  CHECK(b.frame.id == 0x186);
  CHECK(a.stamp <= before + milliseconds(5));  // the kernel's arrival stamp, not the read time
  CHECK(encoders.read(milliseconds(50)).status == CanRead::Status::timeout);
}
