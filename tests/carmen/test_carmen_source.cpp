#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <numbers>

#include "real_lines.hpp"
#include "test_support.hpp"
#include "tslam/hal/carmen/carmen_source.hpp"

using namespace tslam::hal;
using namespace tslam::hal::carmen;
namespace lines = tslam::test::carmen_lines;
using Catch::Contains;

namespace {

std::vector<SensorMessage> drain(CarmenSource& source) {
  std::vector<SensorMessage> messages;
  while (auto m = source.next()) messages.push_back(std::move(*m));
  return messages;
}

LaserRecord fourBeamScan() {
  LaserRecord r;
  r.stamp = timeFromSeconds(10.0);
  r.start_angle_rad = -std::numbers::pi / 2;
  r.angular_resolution_rad = std::numbers::pi / 2;
  r.ranges_m = {2.0f, 3.0f, 0.0f, 81.83f};  // right, ahead, no echo, no return
  return r;
}

}  // namespace

TEST_CASE("toLidarScan: beams to planar points in the laser frame, non-returns dropped") {
  const LidarScan scan = toLidarScan(fourBeamScan(), CarmenSourceConfig{});
  CHECK(scan.stamp == timeFromSeconds(10.0));
  REQUIRE(scan.points.size() == 2);
  CHECK(scan.points[0].x == Approx(0.0f).margin(1e-6));
  CHECK(scan.points[0].y == Approx(-2.0f));
  CHECK(scan.points[1].x == Approx(3.0f));
  CHECK(scan.points[1].y == Approx(0.0f).margin(1e-6));
  for (const auto& p : scan.points) CHECK(p.z == 0.0f);
  CarmenSourceConfig near_only;
  near_only.no_return_range_m = 2.5;
  CHECK(toLidarScan(fourBeamScan(), near_only).points.size() == 1);
  LaserRecord with_max = fourBeamScan();
  with_max.max_range_m = 2.9;  // the line's own maximum wins when smaller
  CHECK(toLidarScan(with_max, CarmenSourceConfig{}).points.size() == 1);
}

TEST_CASE("a real intel FLASER line becomes a scan whose points lie on the measured ranges") {
  const auto record = std::get<LaserRecord>(parseLine(lines::kIntelFlaser, 1));
  const LidarScan scan = toLidarScan(record, CarmenSourceConfig{});
  std::size_t returns = 0;
  for (float r : record.ranges_m) returns += r < 80.0f ? 1 : 0;
  REQUIRE(scan.points.size() == returns);
  CHECK(returns < 180);  // the line has 81.83 m non-returns
  // The first beam looks right (-89.5 deg) at 1.07 m.
  CHECK(scan.points.front().x == Approx(1.07 * std::cos(-89.5 * std::numbers::pi / 180)).margin(1e-5));
  CHECK(scan.points.front().y == Approx(-1.07).margin(1e-3));
  for (const auto& p : scan.points) CHECK(std::isfinite(p.x));
}

TEST_CASE(
    "CarmenSource at the logged stamps merges odometry and scans in stamp order, odometry first at equal stamps") {
  // The real intel lines are written ODOM(.337284) FLASER(.337530) ODOM(.337916);
  // here the second ODOM comes first in the file.
  const std::string text = std::string(lines::kIntelOdom2) + "\n" + lines::kIntelFlaser + "\n" + lines::kIntelOdom +
                           "\n" + "ODOM 1 2 0.5 0.2 0.1 0 976052857.337530 nohost 0.1\n";
  CarmenSourceConfig logged_stamps;
  logged_stamps.retime_window_lines = 0;
  CarmenSource source(parseLogText(text, "order.clf"), logged_stamps);
  CHECK(source.scanCount() == 1);
  CHECK(source.odometryCount() == 3);
  CHECK(source.reorderedLines() == 3);  // every line after the first is older than it
  const auto messages = drain(source);
  REQUIRE(messages.size() == 4);
  CHECK(std::holds_alternative<OdometryPose>(messages[0]));
  CHECK(toNanoseconds(stampOf(messages[0])) == 976052857337284000);
  CHECK(std::holds_alternative<OdometryPose>(messages[1]));  // same stamp as the scan: first
  CHECK(std::holds_alternative<LidarScan>(messages[2]));
  CHECK(toNanoseconds(stampOf(messages[3])) == 976052857337916000);
  const auto& odom = std::get<OdometryPose>(messages[1]);
  CHECK(odom.T_odom_robot.translation().x() == Approx(1.0));
  CHECK(odom.velocity_known);
  CHECK(odom.linear_velocity_m_s.x() == Approx(0.2));
  CHECK(odom.angular_velocity_rad_s.z() == Approx(0.1));
  CHECK(std::string(streamName(messages[0])) == "odometry");
}

TEST_CASE("by default CarmenSource replays in file order, at stamps re-estimated from the logged ones") {
  // Driven 1 m per line along x; the third line is logged before the second.
  const std::string text =
      "ODOM 1 0 0 1 0 0 10.000000 nohost 0\n"
      "ODOM 2 0 0 1 0 0 10.300000 nohost 0\n"
      "ODOM 3 0 0 1 0 0 10.100000 nohost 0\n"
      "ODOM 4 0 0 1 0 0 10.400000 nohost 0\n";
  auto order = [&](std::size_t window) {
    CarmenSourceConfig config;
    config.retime_window_lines = window;
    CarmenSource source(parseLogText(text, "order.clf"), config);
    CHECK(source.reorderedLines() == 1);  // counted on the logged stamps either way
    std::vector<double> x;
    std::optional<Time> previous;
    for (const auto& m : drain(source)) {
      CHECK((!previous || stampOf(m) > *previous));
      previous = stampOf(m);
      x.push_back(std::get<OdometryPose>(m).T_odom_robot.translation().x());
    }
    return x;
  };
  CHECK(order(0) == std::vector<double>{1, 3, 2, 4});
  CHECK(order(CarmenSourceConfig{}.retime_window_lines) == std::vector<double>{1, 2, 3, 4});
}

TEST_CASE("without ODOM lines the odometry comes from the scan lines' robot poses") {
  const std::string text = std::string(lines::kMitFlaser) + "\n";
  CarmenSource source(parseLogText(text, "mit.clf"));
  CHECK(source.odometryFromLaserLines());
  const auto messages = drain(source);
  REQUIRE(messages.size() == 2);
  const auto& odom = std::get<OdometryPose>(messages[0]);
  CHECK(odom.T_odom_robot.translation().x() == Approx(576.536523));
  CHECK_FALSE(odom.velocity_known);
  CHECK(stampOf(messages[1]) == odom.stamp);
  // Asked for ODOM lines only, a log without them yields no odometry at all.
  CarmenSourceConfig odom_only;
  odom_only.odometry = CarmenSourceConfig::Odometry::odom_lines;
  CarmenSource strict(parseLogText(text, "mit.clf"), odom_only);
  CHECK(strict.odometryCount() == 0);
  CHECK(drain(strict).size() == 1);
}

TEST_CASE("T_robot_laser from the scan lines, else from PARAM offsets, only the chosen laser is replayed") {
  CarmenSource fr079(parseLogText(std::string(lines::kFr079Flaser) + "\n", "fr079.clf"));
  CHECK(fr079.T_robot_laser().translation().x() == Approx(-0.04).margin(2e-5));
  CHECK(fr079.extrinsicMismatches() == 0);

  const std::string raw =
      "PARAM robot_frontlaser_offset 0.12 1.0 h 0.0\nPARAM robot_rearlaser_offset -0.3 1.0 h 0.0\n"
      "RAWLASER1 0 -1.5707963 3.1415927 0.0174533 50.0 0.01 0 2 1.0 2.0 0 5.0 h 0.2\n"
      "RAWLASER2 0 -1.5707963 3.1415927 0.0174533 50.0 0.01 0 3 1.0 2.0 3.0 0 5.1 h 0.2\n";
  CarmenSource front(parseLogText(raw, "raw.clf"));
  CHECK(front.T_robot_laser().translation().x() == Approx(0.12));
  CHECK(front.scanCount() == 1);
  CHECK(std::get<LidarScan>(*front.next()).points.size() == 2);

  CarmenSourceConfig rear_config;
  rear_config.laser = LaserSlot::rear;
  CarmenSource rear(parseLogText(raw, "raw.clf"), rear_config);
  CHECK(rear.T_robot_laser().translation().x() == Approx(-0.3));
  CHECK(Eigen::AngleAxisd(rear.T_robot_laser().linear()).angle() == Approx(std::numbers::pi));
  CHECK(std::get<LidarScan>(*rear.next()).points.size() == 3);
}

TEST_CASE("CarmenSource health counts bad lines as garbage and reports the end of the log") {
  const std::string text = std::string(lines::kIntelOdom) + "\nODOM 1 x\n" + lines::kIntelFlaser + "\nFLASER 2 1\n";
  CarmenSource source(parseLogText(text, "bad.clf"));
  auto health = source.health();
  REQUIRE(health.size() == 2);
  CHECK(health[0].stream == "odometry");
  CHECK(health[0].health.state == HealthState::ok);
  CHECK(health[0].health.garbage == 1);
  CHECK(health[1].health.garbage == 1);
  drain(source);
  health = source.health();
  CHECK(health[1].health.state == HealthState::disconnected);
  CHECK(health[1].health.messages == 1);
  CHECK(health[0].health.messages == 1);
  CHECK_THAT(health[1].health.reason, Contains("end of log bad.clf") && Contains("2 bad lines, last at line 4"));
}

TEST_CASE("CarmenSource on an unreadable path throws CarmenLogError") {
  CHECK_THROWS_AS(CarmenSource("/nonexistent/intel.clf.bz2"), CarmenLogError);
}

TEST_CASE("the three real Radish logs replay completely and in order") {
  const auto data = tslam::test::dataDir();
  if (!data) TSLAM_SKIP("TSLAM_DATA_DIR not found");
  struct Expected {
    const char* file;
    std::size_t odom_lines, flaser_lines;
  };
  // Line counts from sequences/radish_2d/README.md.
  for (const Expected& e : {Expected{"intel.clf.bz2", 26915, 13631}, Expected{"fr079.clf.bz2", 8951, 4934},
                            Expected{"mit-csail.clf.bz2", 0, 1988}}) {
    const auto path = *data / "sequences" / "radish_2d" / e.file;
    if (!std::filesystem::exists(path)) TSLAM_SKIP(std::string("missing ") + path.string());
    CarmenSource source(path);
    const LogContents& log = source.log();
    CHECK(log.odometry.size() == e.odom_lines);
    CHECK(log.laserCount("FLASER") == e.flaser_lines);
    CHECK(source.scanCount() == e.flaser_lines);
    CHECK(log.bad_lines.empty());
    CHECK_FALSE(log.truncated);
    std::optional<Time> first, previous;
    std::size_t scans = 0, points = 0, empty_scans = 0, odometry = 0;
    bool ordered = true, finite = true;
    while (auto message = source.next()) {
      const Time stamp = stampOf(*message);
      ordered = ordered && (!previous || stamp >= *previous);
      previous = stamp;
      if (!first) first = stamp;
      if (const auto* scan = std::get_if<LidarScan>(&*message)) {
        ++scans;
        points += scan->points.size();
        empty_scans += scan->points.empty() ? 1 : 0;
        for (const auto& p : scan->points) finite = finite && std::isfinite(p.x) && std::isfinite(p.y);
      } else {
        ++odometry;
      }
    }
    CHECK(ordered);
    CHECK(finite);
    CHECK(scans == e.flaser_lines);
    CHECK(odometry == source.odometryCount());
    const Eigen::Vector3d t = source.T_robot_laser().translation();
    std::cout << "CARMEN " << e.file << ": " << log.lines << " lines, " << scans << " scans (" << points << " points, "
              << empty_scans << " empty), " << odometry << " odometry poses"
              << (source.odometryFromLaserLines() ? " (from FLASER lines)" : " (ODOM lines)") << ", "
              << toSeconds(*previous - *first) << " s, " << log.bad_lines.size() << " bad lines, " << log.unknownCount()
              << " unknown, " << log.params.size() << " params, " << source.reorderedLines()
              << " lines out of stamp order, T_robot_laser t = (" << t.x() << ", " << t.y()
              << "), extrinsic mismatches " << source.extrinsicMismatches() << "\n";
  }
}

TEST_CASE("a FLASER log whose maximum reading is 50 m: readings at 50 m are no return, dropped and counted") {
  // A SICK LMS set to 50 m writes 50.00 where it sees nothing; FLASER lines do
  // not say so, the log's largest reading does.
  const std::string text =
      "FLASER 5 1.50 50.00 12.25 50.00 49.80 0 0 0 0 0 0 100.0 nohost 100.0\n"
      "FLASER 5 50.00 3.00 50.00 50.00 4.00 0.1 0 0 0.1 0 0 100.2 nohost 100.2\n"
      "ODOM 0 0 0 0 0 0 100.0 nohost 100.0\nODOM 0.1 0 0 0 0 0 100.2 nohost 100.2\n";
  CarmenSource source(parseLogText(text, "fifty.clf"));
  REQUIRE(source.maximumRangeFromLog().has_value());
  CHECK(*source.maximumRangeFromLog() == Approx(50.0));
  CHECK(source.laserReadings() == 10);
  CHECK(source.noReturnReadings() == 5);
  std::vector<std::size_t> points;
  for (const auto& message : drain(source))
    if (const auto* scan = std::get_if<LidarScan>(&message)) {
      points.push_back(scan->points.size());
      for (const auto& p : scan->points) CHECK(std::hypot(p.x, p.y) < 49.9f);
    }
  CHECK(points == std::vector<std::size_t>{3, 2});  // 49.80 m is a return
  // The 80 m setting: the log's 81.83 readings, as before.
  CarmenSource intel(parseLogText(std::string(lines::kIntelFlaser) + "\n", "intel.clf"));
  CHECK(intel.noReturnReadings() + std::get<LidarScan>(drain(intel).back()).points.size() == intel.laserReadings());
}

TEST_CASE("a ROBOTLASER line's own maximum range is its no-return reading, the log's largest is not used") {
  LaserRecord line = fourBeamScan();
  line.max_range_m = 50.0;
  line.ranges_m = {2.0f, 50.0f, 49.99f, 30.0f};  // 50.00 as a float reading is no return; 49.99 m is a wall
  CHECK(toLidarScan(line, CarmenSourceConfig{}).points.size() == 3);
  LogContents log;
  log.lasers = {line};
  log.lasers.push_back(fourBeamScan());  // FLASER-like: no maximum of its own, 81.83 at most
  log.lasers.back().slot = LaserSlot::rear;
  const auto maximum = fillMaximumRangeFromLog(log);
  CHECK(maximum.count(LaserSlot::front) == 0);
  CHECK(maximum.at(LaserSlot::rear) == Approx(81.83));
  CHECK(*log.lasers[0].max_range_m == 50.0);
  CHECK(*log.lasers[1].max_range_m == Approx(81.83));
  CHECK(isNoReturn(49.9995, 50.0));
  CHECK_FALSE(isNoReturn(49.99, 50.0));
}
