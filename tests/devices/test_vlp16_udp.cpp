// VLP-16 over UDP: the simulator's data packets sent over loopback at the
// sensor's real rate, with loss, duplicates, reordering, garbage and
// dual-return packets injected; the scans must equal the codec's assembly
// of the clean packet stream.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <thread>

#include "emulation.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/hal/devices/vlp16_udp.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

namespace vlp = codec::vlp16;

class UdpSender {
 public:
  explicit UdpSender(int port) : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~UdpSender() { ::close(fd_); }
  void send(const std::vector<std::uint8_t>& bytes) {
    ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

void setTimestamp(std::vector<std::uint8_t>& bytes, std::uint32_t us) {
  for (int i = 0; i < 4; ++i) bytes[1200 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(us >> (8 * i));
}

std::vector<LidarPacket> simulatorPackets(double duration_s) {
  sim::Simulator sim(tslam::test::smallSim(duration_s, false, false, true));
  std::vector<LidarPacket> packets;
  while (auto m = sim.next()) packets.push_back(std::get<LidarPacket>(*m));
  return packets;
}

}  // namespace

TEST_CASE("VLP-16 over UDP loopback at real rate: loss, duplicates, reordering, garbage, hour wrap") {
  if (tslam::test::underEmulator()) TSLAM_SKIP("real-rate UDP stream: the receiver under qemu cannot keep up");
  std::vector<LidarPacket> packets = simulatorPackets(0.32);
  REQUIRE(packets.size() > 200);
  // The sensor's clock crosses the top of the hour 0.1 s into the stream.
  constexpr std::uint32_t kShiftUs = 3'600'000'000u - 100'000u;
  for (LidarPacket& p : packets) {
    const auto us = static_cast<std::uint32_t>(toNanoseconds(p.stamp) / 1000);
    setTimestamp(p.bytes, (us + kShiftUs) % 3'600'000'000u);
  }
  constexpr std::size_t kLost = 50, kDuplicated = 80, kSwapped = 100;

  // Reference: the codec's assembler on the packets that got through, in order.
  vlp::ScanAssembler reference;
  std::vector<LidarScan> expected;
  for (std::size_t i = 0; i < packets.size(); ++i) {
    if (i == kLost) continue;
    const auto us = static_cast<std::int64_t>(toNanoseconds(packets[i].stamp) / 1000);
    if (auto scan = reference.add({timeFromNanoseconds(us * 1000), packets[i].bytes})) expected.push_back(*scan);
  }
  REQUIRE(expected.size() >= 2);

  Vlp16UdpConfig config;
  config.bind_address = "127.0.0.1";
  config.port = 0;
  config.stale_timeout = milliseconds(100);
  Vlp16UdpLidar lidar(config);
  lidar.open();
  REQUIRE(lidar.boundPort() > 0);

  std::thread sensor([&] {
    UdpSender out(lidar.boundPort());
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < packets.size(); ++i) {
      std::this_thread::sleep_until(start + packets[i].stamp.time_since_epoch());
      if (i == kLost) continue;
      if (i == kSwapped) continue;  // sent after the next one
      out.send(packets[i].bytes);
      if (i == kSwapped + 1) out.send(packets[kSwapped].bytes);
      if (i == kDuplicated) out.send(packets[i].bytes);
      if (i == 120) out.send(std::vector<std::uint8_t>(100, 0xAB));
      if (i == 130) {
        auto broken = packets[i].bytes;
        broken[300] = 0x00;  // a block flag
        out.send(broken);
      }
      if (i == 140) {
        auto dual = packets[i].bytes;
        dual[1204] = 0x39;
        out.send(dual);
      }
    }
  });
  std::vector<LidarScan> got;
  for (;;) {
    auto r = lidar.read(milliseconds(150));
    if (r.status != ReadStatus::message) break;
    got.push_back(std::move(*r.message));
  }
  sensor.join();

  REQUIRE(got.size() == expected.size());
  const Duration offset = got[0].stamp - expected[0].stamp;
  for (std::size_t s = 0; s < got.size(); ++s) {
    CHECK(got[s].stamp - expected[s].stamp == offset);
    REQUIRE(got[s].points.size() == expected[s].points.size());
    for (std::size_t k = 0; k < got[s].points.size(); k += 97) {
      CHECK(got[s].points[k].x == expected[s].points[k].x);
      CHECK(got[s].points[k].ring == expected[s].points[k].ring);
      CHECK(got[s].points[k].time_offset_s == Approx(expected[s].points[k].time_offset_s).margin(1e-6));
    }
    CHECK(got[s].points.back().time_offset_s > 0.09f);  // a 10 Hz rotation spans ~0.1 s
  }
  const Vlp16UdpStats& st = lidar.stats();
  CHECK(st.lost == 1);
  CHECK(st.duplicates == 1);
  CHECK(st.late == 0);
  CHECK(st.garbage == 2);
  CHECK(st.dual_return == 1);
  CHECK(st.packets == packets.size() - 1);
  const Health h = lidar.health();
  CHECK(h.state == HealthState::stale);  // the sensor stopped sending
  CHECK_THAT(h.reason, Contains("no data packet") && Contains("dual-return"));
  CHECK(h.garbage == 3);
}

TEST_CASE("VLP-16 UDP: a port already taken and a bad address are clear errors") {
  Vlp16UdpConfig config;
  config.bind_address = "127.0.0.1";
  config.port = 0;
  Vlp16UdpLidar first(config);
  first.open();
  config.port = first.boundPort();
  Vlp16UdpLidar second(config);
  CHECK_THROWS_WITH(second.open(), Contains("cannot bind") && Contains("in use"));
  config.bind_address = "lidar.local";
  Vlp16UdpLidar bad(config);
  CHECK_THROWS_WITH(bad.open(), Contains("not an IPv4 address"));
  config.port = 70000;
  CHECK_THROWS_WITH(Vlp16UdpLidar(config), Contains("70000"));
}
