#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "carmen_test_util.hpp"
#include "real_lines.hpp"
#include "test_support.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"

using namespace tslam::hal;
using namespace tslam::hal::carmen;
namespace lines = tslam::test::carmen_lines;
using Catch::Contains;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

template <class Record>
Record parsedAs(const char* line) {
  LineRecord record = parseLine(line, 7);
  if (const auto* bad = std::get_if<BadLine>(&record)) FAIL("unexpected bad line: " << bad->reason);
  REQUIRE(std::holds_alternative<Record>(record));
  return std::get<Record>(record);
}

BadLine badLine(const std::string& line, std::size_t number = 3) {
  LineRecord record = parseLine(line, number);
  REQUIRE(std::holds_alternative<BadLine>(record));
  return std::get<BadLine>(record);
}

// A ROBOTLASER1 line made by hand: 3 beams from -90 deg at 1 deg, max 50 m,
// laser 0.1 m ahead of the robot heading 0.5 rad.
const std::string kRobotLaser =
    "ROBOTLASER1 0 -1.5707963 3.1415927 0.0174533 50.0 0.01 0 3 1.0 2.0 60.0 3 10 20 30 "
    "1.0877583 2.0479426 0.5 1.0 2.0 0.5 0.3 0.1 0.5 0.2 0 1234.500000 host 0.1";
const std::string kRobotLaserOldLayout =
    "ROBOTLASER1 0 -1.5707963 3.1415927 0.0174533 50.0 0.01 0 3 1.0 2.0 60.0 "
    "1.0877583 2.0479426 0.5 1.0 2.0 0.5 0.3 0.1 0.5 0.2 1234.500000 host 0.1";

}  // namespace

TEST_CASE("parseTimestamp converts decimal seconds to exact nanoseconds") {
  CHECK(toNanoseconds(*parseTimestamp("976052857.337284")) == 976052857337284000);
  CHECK(toNanoseconds(*parseTimestamp("1211.520329")) == 1211520329000);
  CHECK(toNanoseconds(*parseTimestamp("12")) == 12000000000);
  CHECK(toNanoseconds(*parseTimestamp("0.123456789")) == 123456789);
  CHECK(toNanoseconds(*parseTimestamp("9223372036.854775807")) == std::numeric_limits<std::int64_t>::max());
  for (const char* bad :
       {"", "-1.0", "1.2.3", "abc", "1.0123456789", "1e9", ".5x", "9223372036.854775808", "9762052857"}) {
    INFO(bad);
    CHECK_FALSE(parseTimestamp(bad).has_value());
  }
}

TEST_CASE("a real intel ODOM line gives the pose, velocities and ipc stamp") {
  const auto odom = parsedAs<OdometryRecord>(lines::kIntelOdom);
  CHECK(odom.odom_robot.x == 0.0);
  CHECK(odom.odom_robot.theta == Approx(-0.002458));
  CHECK(toNanoseconds(odom.stamp) == 976052857337284000);
  CHECK(odom.line == 7);
  const auto moving = parsedAs<OdometryRecord>(lines::kFr079OdomMoving);
  CHECK(moving.odom_robot.x == Approx(-8.830516));
  CHECK(moving.odom_robot.y == Approx(9.040657));
  CHECK(moving.tv_m_s == Approx(0.4885));
  CHECK(moving.rv_rad_s == Approx(0.000084));
  CHECK(toNanoseconds(moving.stamp) == 1226613175000);
}

TEST_CASE("a real intel FLASER line: 180 beams at 1 deg from -89.5 deg, laser at the robot") {
  const auto scan = parsedAs<LaserRecord>(lines::kIntelFlaser);
  CHECK(scan.message == "FLASER");
  CHECK(scan.slot == LaserSlot::front);
  REQUIRE(scan.ranges_m.size() == 180);
  CHECK(scan.ranges_m.front() == Approx(1.07f));
  CHECK(scan.ranges_m[87] == Approx(81.83f));  // a no-return reading as the log writes it
  CHECK(scan.ranges_m[88] == Approx(11.58f));
  CHECK(scan.ranges_m.back() == Approx(1.05f));
  CHECK(scan.start_angle_rad == Approx(-89.5 * kDeg));
  CHECK(scan.angular_resolution_rad == Approx(1.0 * kDeg));
  CHECK_FALSE(scan.max_range_m.has_value());
  CHECK(toNanoseconds(scan.stamp) == 976052857337530000);
  REQUIRE(scan.T_robot_laser().has_value());
  CHECK(scan.T_robot_laser()->isApprox(Eigen::Isometry3d::Identity()));
}

TEST_CASE("a real fr079 FLASER line: 360 beams, the laser 4 cm behind the robot centre") {
  const auto scan = parsedAs<LaserRecord>(lines::kFr079Flaser);
  REQUIRE(scan.ranges_m.size() == 360);
  CHECK(scan.angular_resolution_rad == Approx(0.5 * kDeg));
  CHECK(scan.start_angle_rad == Approx(-89.75 * kDeg));
  // laser (-2.994295, 8.292039), robot (-3.034287, 8.291214), both heading -3.120965:
  // the offset (0.039992, 0.000825) turned by +3.120965 is (-0.039999, 0.000000).
  const Eigen::Isometry3d T = *scan.T_robot_laser();
  CHECK(T.translation().x() == Approx(-0.04).margin(2e-5));
  CHECK(T.translation().y() == Approx(0.0).margin(2e-5));
  CHECK(Eigen::AngleAxisd(T.linear()).angle() == Approx(0.0).margin(1e-9));
  CHECK(toNanoseconds(scan.stamp) == 1211520329000);
}

TEST_CASE("a real mit-csail FLASER line: 361 beams over exactly 180 deg, odometry embedded") {
  const auto scan = parsedAs<LaserRecord>(lines::kMitFlaser);
  REQUIRE(scan.ranges_m.size() == 361);
  CHECK(scan.start_angle_rad == Approx(-90.0 * kDeg));
  CHECK(scan.start_angle_rad + 360 * scan.angular_resolution_rad == Approx(90.0 * kDeg));
  REQUIRE(scan.odom_robot.has_value());
  CHECK(scan.odom_robot->x == Approx(576.536523));
  CHECK(scan.odom_robot->theta == Approx(-2.255213));
  CHECK(toNanoseconds(scan.stamp) == 1134864629895182000);
}

TEST_CASE("PARAM lines with and without the ipc stamp, comments and blank lines") {
  const auto param = parsedAs<ParamRecord>(lines::kIntelParam);
  CHECK(param.name == "robot_frontlaser_offset");
  CHECK(param.value == "0.0");
  const auto with_stamp = parsedAs<ParamRecord>("PARAM robot_front_laser_max 80.99 1071078718.462518 merci 1.0");
  CHECK(with_stamp.value == "80.99");
  for (const char* line : {lines::kIntelHeader, "", "   \r", "#"}) {
    const auto skipped = parsedAs<SkippedLine>(line);
    CHECK(skipped.kind == SkippedLine::Kind::blank_or_comment);
  }
}

TEST_CASE("ROBOTLASER1 lines, with remissions and in the oldest layout without") {
  for (const std::string& line : {kRobotLaser, kRobotLaserOldLayout}) {
    INFO(line);
    const auto scan = parsedAs<LaserRecord>(line.c_str());
    CHECK(scan.slot == LaserSlot::front);
    REQUIRE(scan.ranges_m.size() == 3);
    CHECK(scan.ranges_m[2] == 60.0f);
    CHECK(scan.max_range_m == Approx(50.0));
    CHECK(scan.start_angle_rad == Approx(-90.0 * kDeg));
    CHECK(scan.angular_resolution_rad == Approx(1.0 * kDeg));
    REQUIRE(scan.velocity.has_value());
    CHECK(scan.velocity->x() == Approx(0.3));
    CHECK(scan.velocity->y() == Approx(0.1));
    const Eigen::Isometry3d T = *scan.T_robot_laser();
    CHECK(T.translation().x() == Approx(0.1).margin(1e-6));
    CHECK(T.translation().y() == Approx(0.0).margin(1e-6));
    CHECK(toNanoseconds(scan.stamp) == 1234500000000);
  }
  CHECK(parsedAs<LaserRecord>(kRobotLaser.c_str()).remissions == std::vector<float>{10, 20, 30});
  CHECK(parsedAs<LaserRecord>(kRobotLaserOldLayout.c_str()).remissions.empty());
}

TEST_CASE("RAWLASER1..4 and RLASER lines name their laser slot, RAWLASER has no pose") {
  const auto raw =
      parsedAs<LaserRecord>("RAWLASER3 0 -1.5707963 3.1415927 0.0174533 50.0 0.01 0 2 1.0 2.0 0 5.25 h 0.2");
  CHECK(raw.slot == LaserSlot::third);
  CHECK(raw.ranges_m.size() == 2);
  CHECK_FALSE(raw.odom_robot.has_value());
  CHECK_FALSE(raw.T_robot_laser().has_value());
  CHECK(toNanoseconds(raw.stamp) == 5250000000);
  const auto rear = parsedAs<LaserRecord>("RLASER 2 1.0 2.0 0 0 3.14159 0 0 0 9.5 h 0.1");
  CHECK(rear.slot == LaserSlot::rear);
  CHECK(Eigen::AngleAxisd(rear.T_robot_laser()->linear()).angle() == Approx(3.14159));
}

TEST_CASE("malformed lines become bad lines naming the line, the message and the field") {
  struct Case {
    std::string line;
    std::string reason;
  };
  const std::vector<Case> cases{
      {"FLASER 3 1.0 2.0 0 0 0 0 0 0 100.0 host 0.1",
       "FLASER: num_readings is 3: expected 12 fields after it, found 11"},
      {"ODOM 1.0 abc 0 0 0 0 100.0 host 0.1", "ODOM: odometry y is 'abc': not a finite number"},
      {"ODOM 1 2 3 4 5 6 soon host 0.1", "ODOM: ipc_timestamp is 'soon': not a timestamp"},
      {"ODOM 1 2 3 4 5 6 100.0", "ODOM: expected 3 fields (ipc_timestamp hostname logger_timestamp)"},
      {"ODOM 1 2 3", "ODOM: line ends before tv"},
      {"FLASER 2 1.0 nan 0 0 0 0 0 0 100.0 host 0.1", "FLASER: range 1 is 'nan': not a finite number"},
      {"FLASER 2 1.0 -2.0 0 0 0 0 0 0 100.0 host 0.1", "FLASER: range 1 is negative"},
      {"FLASER many 1.0", "FLASER: num_readings is 'many'"},
      {"RAWLASER1 0 -1.57 3.14 0 50 0.01 0 1 1.0 0 5.0 h 0.1", "RAWLASER1: field_of_view / angular_resolution"},
      {"RAWLASER2 0 -1.57 3.14 0.01 -5 0.01 0 1 1.0 0 5.0 h 0.1", "RAWLASER2: maximum_range is not positive"},
      {"ROBOTLASER1 0 -1.57 3.14 0.01 50 0.01 0 3 1 2 3 2 1 1 0 0 0 0 0 0 0 0 0 0 0 5.0 h 0.1",
       "ROBOTLASER1: num_remissions is 2, neither 0 nor num_readings"},
      {std::string(lines::kIntelFlaser).substr(0, 400), "FLASER: num_readings is 180: expected 189 fields"},
  };
  for (const Case& c : cases) {
    INFO(c.line);
    const BadLine bad = badLine(c.line, 42);
    CHECK(bad.line == 42);
    CHECK_THAT(bad.reason, Contains(c.reason));
  }
}

TEST_CASE("a log text: records kept, bad lines reported by number, unknown messages counted") {
  const std::string text = std::string(lines::kIntelHeader) + "\n" + lines::kIntelParam + "\n" + lines::kIntelOdom +
                           "\n" + "ODOM 1 2\n" + lines::kIntelFlaser + "\r\n" + "SYNC tag 1.0 h 0.0\n" +
                           "FROBNICATE 1 2 3\n" + "FROBNICATE 4\n" + "FLASER 1 1.0 0 0 0 0 0 0\n" +
                           lines::kIntelOdom2;  // no final newline
  const LogContents log = parseLogText(text, "test.clf");
  CHECK(log.lines == 10);
  CHECK(log.comment_lines == 1);
  CHECK(log.params.at("robot_frontlaser_offset") == "0.0");
  CHECK(log.odometry.size() == 2);
  CHECK(log.odometry.back().line == 10);
  REQUIRE(log.lasers.size() == 1);
  CHECK(log.lasers[0].line == 5);
  CHECK(log.laserCount("FLASER") == 1);
  CHECK(log.skipped_known.at("SYNC") == 1);
  CHECK(log.unknown_messages.at("FROBNICATE") == 2);
  CHECK(log.unknownCount() == 2);
  REQUIRE(log.bad_lines.size() == 2);
  CHECK(log.bad_lines[0].line == 4);
  CHECK(log.bad_lines[1].line == 9);
  CHECK_FALSE(log.truncated);
}

TEST_CASE("readLog reads plain and bzip2 files (also concatenated streams) alike") {
  tslam::test::TempDir dir;
  const std::string text = std::string(lines::kIntelParam) + "\n" + lines::kIntelOdom + "\n" + lines::kIntelFlaser +
                           "\n" + lines::kIntelOdom2 + "\n" + "BAD LINE\n" + lines::kMitFlaser + "\n";
  tslam::test::writeFile(dir / "log.clf", text);
  tslam::test::writeFile(dir / "log.clf.bz2", tslam::test::bzip2Compress(text));
  tslam::test::writeFile(dir / "named-plain.gz", tslam::test::bzip2Compress(text.substr(0, 100)) +
                                                     tslam::test::bzip2Compress(text.substr(100)));
  for (const char* name : {"log.clf", "log.clf.bz2", "named-plain.gz"}) {
    INFO(name);
    const LogContents log = readLog(dir / name);
    CHECK(log.lines == 6);
    CHECK(log.odometry.size() == 2);
    REQUIRE(log.lasers.size() == 2);
    CHECK(log.lasers[1].ranges_m.size() == 361);
    CHECK(log.unknown_messages.at("BAD") == 1);
    CHECK(log.bad_lines.empty());
    CHECK_FALSE(log.truncated);
  }
}

TEST_CASE("a large bzip2 log decompresses across many chunks without losing a line") {
  tslam::test::TempDir dir;
  std::string text;
  constexpr int kLines = 3000;  // ~2.7 MB of text, far beyond one decompression buffer
  for (int i = 0; i < kLines; ++i) text += std::string(lines::kIntelFlaser) + "\n";
  tslam::test::writeFile(dir / "big.clf.bz2", tslam::test::bzip2Compress(text));
  const LogContents log = readLog(dir / "big.clf.bz2");
  CHECK(log.lines == kLines);
  CHECK(log.lasers.size() == kLines);
  CHECK(log.bad_lines.empty());
}

TEST_CASE("a truncated bzip2 log keeps the lines before the cut and reports the truncation") {
  tslam::test::TempDir dir;
  std::string text;  // ~450 kB in 100 kB blocks: the cut loses the last block only
  for (int i = 0; i < 5000; ++i) text += std::string(lines::kIntelOdom) + "\n";
  const std::string compressed = tslam::test::bzip2Compress(text, 1);
  tslam::test::writeFile(dir / "cut.clf.bz2", compressed.substr(0, compressed.size() - 20));
  const LogContents log = readLog(dir / "cut.clf.bz2");
  CHECK(log.truncated);
  REQUIRE_FALSE(log.bad_lines.empty());
  CHECK_THAT(log.bad_lines.back().reason, Contains("truncated"));
  CHECK(log.bad_lines.back().line == log.lines + 1);
  CHECK(log.odometry.size() > 3000);
  CHECK(log.odometry.size() < 5000);
}

TEST_CASE("readLog on a missing file or a folder throws naming the path") {
  tslam::test::TempDir dir;
  CHECK_THROWS_WITH(readLog(dir / "nope.clf"), Contains("nope.clf: cannot open"));
  CHECK_THROWS_WITH(readLog(dir.path()), Contains("is a directory"));
}

namespace {

// ODOM lines driving 0.1 m per line along x, one every 0.1 s; the logger
// stamps them in bursts of `burst` lines, all at the burst's last line's time
// (plus 0.1 ms each), as intel's logger does; burst 1 is a steady log.
std::string odometryLog(int lines, int burst) {
  std::string text;
  char line[160];
  for (int i = 0; i < lines; ++i) {
    const int last_of_burst = (i / burst + 1) * burst - 1;
    const double logged = 100.0 + 0.1 * last_of_burst + 1e-4 * (i % burst);
    std::snprintf(line, sizeof line, "ODOM %.3f 0 0 1 0 0 %.6f nohost %.6f\n", 0.1 * i, logged, logged);
    text += line;
  }
  return text;
}

}  // namespace

TEST_CASE("retimeInFileOrder spreads a bursty log's stamps evenly in file order and keeps the logged ones") {
  LogContents log = parseLogText(odometryLog(100, 10), "bursty.clf");
  REQUIRE(log.odometry.size() == 100);
  const RetimeStats stats = retimeInFileOrder(log, 10);
  CHECK(stats.window_lines == 10);
  CHECK(stats.lines == 100);
  CHECK(stats.shifted_over_50ms > 50);
  CHECK(stats.max_shift_s < 1.0);
  double smallest_step = 1e9, largest_step = 0;
  for (std::size_t i = 0; i < log.odometry.size(); ++i) {
    const auto& r = log.odometry[i];
    CHECK(toSeconds(r.logged_stamp) == Approx(100.0 + 0.1 * (static_cast<double>(i / 10) * 10 + 9) + 1e-4 * (i % 10)));
    if (i == 0) continue;
    const double step = toSeconds(r.stamp - log.odometry[i - 1].stamp);
    CHECK(step > 0.0);
    if (i > 10 && i < 90) {  // away from the ends, where the window is cut short
      smallest_step = std::min(smallest_step, step);
      largest_step = std::max(largest_step, step);
    }
  }
  // Logged: 0.1 ms within a burst, 0.9991 s between bursts; re-estimated: 0.1 s on average.
  CHECK(smallest_step > 0.04);
  CHECK(largest_step < 0.16);
}

TEST_CASE("retimeInFileOrder leaves a steadily stamped log as it is, window 0 changes nothing") {
  LogContents steady = parseLogText(odometryLog(60, 1), "steady.clf");
  const RetimeStats stats = retimeInFileOrder(steady, 25);
  CHECK(stats.shifted_over_50ms == 0);
  CHECK(stats.max_shift_s < 1e-6);
  for (const auto& r : steady.odometry) CHECK(std::abs(toSeconds(r.stamp - r.logged_stamp)) < 1e-6);

  LogContents bursty = parseLogText(odometryLog(30, 10), "bursty.clf");
  const RetimeStats none = retimeInFileOrder(bursty, 0);
  CHECK(none.lines == 0);
  for (const auto& r : bursty.odometry) CHECK(r.stamp == r.logged_stamp);
}
