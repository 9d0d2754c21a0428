// Xsens MT IMU on a serial line, through a pseudo-terminal: the simulator's
// samples as Xbus bytes written in odd-sized chunks with garbage and a
// corrupt message, then the line unplugged and plugged back in.
#include <catch2/catch.hpp>
#include <random>
#include <thread>

#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/hal/devices/xsens_imu.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

std::vector<ImuSample> simulatorImu(double duration_s) {
  sim::Simulator sim(tslam::test::smallSim(duration_s, false, true, false));
  std::vector<ImuSample> samples;
  while (auto m = sim.next()) samples.push_back(std::get<ImuSample>(*m));
  return samples;
}

// Writes bytes in random 1..40-byte pieces with short pauses (partial reads).
void writeInPieces(tslam::test::PtyPair& pty, const std::vector<std::uint8_t>& bytes, std::mt19937& rng) {
  std::uniform_int_distribution<std::size_t> piece(1, 40);
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min(piece(rng), bytes.size() - at);
    pty.write(std::span(bytes.data() + at, n));
    at += n;
    if (rng() % 8 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));
  }
}

std::vector<ImuSample> readAll(XsensImuDevice& imu, std::size_t count) {
  std::vector<ImuSample> got;
  while (got.size() < count) {
    auto r = imu.read(milliseconds(300));
    if (r.status != ReadStatus::message) break;
    got.push_back(*r.message);
  }
  return got;
}

void checkSame(const std::vector<ImuSample>& got, const std::vector<ImuSample>& truth, Duration offset) {
  REQUIRE(got.size() == truth.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i].stamp - truth[i].stamp == offset);
    CHECK(got[i].angular_velocity_rad_s.isApprox(truth[i].angular_velocity_rad_s, 1e-6));
    CHECK(got[i].linear_acceleration_m_s2.isApprox(truth[i].linear_acceleration_m_s2, 1e-6));
  }
}

}  // namespace

TEST_CASE("Xsens IMU through a pty: partial reads, garbage, checksum failures, unplug and replug") {
  const std::vector<ImuSample> truth = simulatorImu(1.0);
  REQUIRE(truth.size() == 201);
  tslam::test::TempDir dir;
  const auto link = dir / "ttyIMU";
  auto pty = std::make_unique<tslam::test::PtyPair>();
  tslam::test::pointSymlink(link, pty->slavePath());

  XsensImuConfig config;
  config.port = link.string();
  config.baud = 921600;
  config.stale_timeout = milliseconds(100);
  config.reconnect_interval = milliseconds(10);
  XsensImuDevice imu(config);
  imu.open();

  // First 120 samples; sample 40's message corrupted (dropped: the counter
  // gap says one was lost), garbage with false preambles before sample 60.
  constexpr std::size_t kFirst = 120, kCorrupt = 40;
  std::vector<std::uint8_t> bytes;
  for (std::size_t i = 0; i < kFirst; ++i) {
    std::vector<std::uint8_t> message = tslam::test::imuBytes(truth[i], static_cast<std::uint16_t>(i));
    if (i == kCorrupt) message[10] ^= 0x5A;
    if (i == 60) bytes.insert(bytes.end(), {0x00, 0xFA, 0x13, 0xFA, 0xFF, 0x36, 0xF0, 0x42, 0xFA});
    bytes.insert(bytes.end(), message.begin(), message.end());
  }
  std::mt19937 rng(7);
  std::thread writer([&] { writeInPieces(*pty, bytes, rng); });
  std::vector<ImuSample> got = readAll(imu, kFirst - 1);
  writer.join();
  std::vector<ImuSample> expected(truth.begin(), truth.begin() + kFirst);
  expected.erase(expected.begin() + kCorrupt);
  checkSame(got, expected, got.at(0).stamp - expected.at(0).stamp);
  XsensImuStats st = imu.stats();
  CHECK(st.checksum_errors >= 1);
  CHECK(st.skipped_bytes >= 9);
  CHECK(st.lost == 1);
  CHECK(imu.health().garbage > 0);

  // Silent: stale, then unplugged: disconnected, naming the line.
  CHECK(imu.read(milliseconds(150)).status == ReadStatus::timeout);
  CHECK(imu.health().state == HealthState::stale);
  CHECK_THAT(imu.health().reason, Contains("no IMU data"));
  pty->close();
  auto lost = imu.read(milliseconds(100));
  CHECK(lost.status == ReadStatus::disconnected);
  CHECK_THAT(lost.reason, Contains("ttyIMU"));
  CHECK(imu.health().state == HealthState::disconnected);

  // Plugged back in: the rest of the stream arrives at the same path.
  pty = std::make_unique<tslam::test::PtyPair>();
  tslam::test::pointSymlink(link, pty->slavePath());
  std::this_thread::sleep_for(milliseconds(15));
  CHECK(imu.read(milliseconds(20)).status == ReadStatus::timeout);  // reopened, nothing sent yet
  CHECK(imu.health().state != HealthState::disconnected);
  std::vector<std::uint8_t> rest;
  for (std::size_t i = kFirst; i < truth.size(); ++i) {
    const auto message = tslam::test::imuBytes(truth[i], static_cast<std::uint16_t>(i));
    rest.insert(rest.end(), message.begin(), message.end());
  }
  writer = std::thread([&] { writeInPieces(*pty, rest, rng); });
  std::vector<ImuSample> after = readAll(imu, truth.size() - kFirst);
  writer.join();
  REQUIRE(after.size() == truth.size() - kFirst);
  CHECK(after.front().stamp > got.back().stamp);
  checkSame(after, std::vector<ImuSample>(truth.begin() + kFirst, truth.end()),
            got.at(0).stamp - expected.at(0).stamp);  // the same clock mapping as before
  CHECK(imu.stats().reconnects == 1);
  CHECK(imu.health().state == HealthState::ok);
}

TEST_CASE("Xsens IMU: a missing tty and a non-standard rate are clear errors") {
  XsensImuDevice missing({"/nonexistent/ttyUSB7", 115200});
  CHECK_THROWS_WITH(missing.open(), Contains("/nonexistent/ttyUSB7") && Contains("No such file"));
  CHECK(missing.read(milliseconds(10)).status == ReadStatus::disconnected);
  tslam::test::PtyPair pty;
  XsensImuDevice odd({pty.slavePath(), 123456});
  CHECK_THROWS_WITH(odd.open(), Contains("123456 baud"));
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "plain.txt", "not a tty");
  XsensImuDevice file({(dir / "plain.txt").string(), 115200});
  CHECK_THROWS_WITH(file.open(), Contains("not a terminal"));
}
