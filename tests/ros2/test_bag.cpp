// BagSource on bags written by the official libraries (make_bag.mjs): topics
// found by type, the mounting from /tf_static, stamp order, and a clear error
// for every bag it cannot run on.
#include <catch2/catch.hpp>
#include <fstream>

#include "bag_fixtures.hpp"
#include "test_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/recover.hpp"
#include "tslam/hal/log/replay_source.hpp"
#include "tslam/hal/ros2/bag_source.hpp"

using namespace tslam::hal;
using namespace tslam::hal::ros2;
using namespace tslam::test::ros2;
using Catch::Contains;

namespace {

constexpr std::uint64_t kMs = 1'000'000;

// Stamps from 1 s on: a zero stamp is "not set" (the log time is taken).
constexpr std::uint64_t kStart_ms = 1000;

LidarScan sampleScan(int i) {
  LidarScan scan;
  scan.stamp = timeFromNanoseconds(static_cast<std::int64_t>((kStart_ms + 100 * i) * kMs));
  for (int k = 0; k < 50; ++k)
    scan.points.push_back({static_cast<float>(k), static_cast<float>(i), 0.5f, 7.f, static_cast<std::uint16_t>(k % 16),
                           0.001f * static_cast<float>(k)});
  return scan;
}

Eigen::Isometry3d T_base_lidar() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.25, 0.0, 0.75);
  T.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// 2 s of a robot: clouds at 10 Hz logged 0.1 s after their stamp (at the
// sweep's end), IMU at 100 Hz, odometry at 50 Hz, a custom type, /tf_static.
void writeRobotBag(const tslam::test::TempDir& dir, const std::filesystem::path& bag, bool second_cloud = false,
                   std::size_t chunk_size = 1 << 20) {
  BagPlan plan(dir.path());
  plan.chunkSize(chunk_size);
  plan.channel("/tf_static", "tf2_msgs/msg/TFMessage");
  plan.channel("/points", "sensor_msgs/msg/PointCloud2");
  if (second_cloud) plan.channel("/points_filtered", "sensor_msgs/msg/PointCloud2");
  plan.channel("/imu", "sensor_msgs/msg/Imu");
  plan.channel("/odom", "nav_msgs/msg/Odometry");
  plan.channel("/battery", "my_msgs/msg/Battery", "float32 voltage\nuint8 percent");
  plan.message("/tf_static", 0, tfStatic(Time{}, {{"velodyne", T_base_lidar()}, {"imu_link", Eigen::Isometry3d::Identity()}}));
  for (std::uint64_t ms = 0; ms <= 2000; ms += 10) {
    const std::uint64_t log_ns = (kStart_ms + ms) * kMs;
    const Time t = timeFromNanoseconds(static_cast<std::int64_t>(log_ns));
    if (ms % 100 == 0) {
      const int i = static_cast<int>(ms / 100);
      plan.message("/points", log_ns + 100 * kMs, pointCloud2(sampleScan(i), "velodyne", plan));
      if (second_cloud) plan.message("/points_filtered", log_ns + 100 * kMs, pointCloud2(sampleScan(i), "velodyne", plan));
      plan.message("/battery", log_ns, {{"voltage", 24.5}, {"percent", 90}});
    }
    ImuSample imu;
    imu.stamp = t;
    imu.angular_velocity_rad_s = {0.0, 0.0, 0.1};
    imu.linear_acceleration_m_s2 = {0.0, 0.0, 9.81};
    plan.message("/imu", log_ns, tslam::test::ros2::imu(imu, "imu_link"));
    if (ms % 20 == 0) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation().x() = 0.5 * static_cast<double>(ms) * 1e-3;
      plan.message("/odom", log_ns, odometry(t, T, {0.5, 0, 0}, {0, 0, 0}));
    }
  }
  plan.write(bag);
}

#define REQUIRE_NODE()                                    \
  do {                                                    \
    if (const auto why = whyNoNode()) TSLAM_SKIP(*why);   \
  } while (0)

}  // namespace

TEST_CASE("a ROS 2 bag: topics by type, unknown types skipped, mounting from /tf_static, served in stamp order") {
  REQUIRE_NODE();
  tslam::test::TempDir dir;
  writeRobotBag(dir, dir / "robot.mcap");
  BagSource source(dir / "robot.mcap");
  const BagLayout& layout = source.layout();
  CHECK(layout.used.at(TopicKind::lidar).topic == "/points");
  CHECK(layout.used.at(TopicKind::imu).topic == "/imu");
  CHECK(layout.used.at(TopicKind::odometry).topic == "/odom");
  REQUIRE(layout.skipped.size() == 1);
  CHECK(layout.skipped[0].type == "my_msgs/msg/Battery");
  CHECK_THAT(describeLayout(layout), Contains("skipped: /battery (my_msgs/msg/Battery)"));
  CHECK(layout.base_frame == "base_link");
  CHECK(layout.frame_ids.at(TopicKind::lidar) == "velodyne");
  CHECK(layout.T_base_sensor.at(TopicKind::lidar).isApprox(T_base_lidar(), 1e-12));
  CHECK(layout.T_base_sensor.at(TopicKind::imu).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  CHECK_FALSE(source.planar());

  std::size_t scans = 0, imus = 0, odoms = 0;
  Time last{};
  while (const auto m = source.next()) {
    CHECK(stampOf(*m) >= last);
    last = stampOf(*m);
    if (const auto* scan = std::get_if<LidarScan>(&*m)) {
      const LidarScan want = sampleScan(static_cast<int>(scans++));
      CHECK(scan->stamp == want.stamp);
      REQUIRE(scan->points.size() == want.points.size());
      CHECK(scan->points[7].x == want.points[7].x);
      CHECK(scan->points[7].ring == want.points[7].ring);
      CHECK(scan->points[7].intensity == 7.f);
      CHECK(scan->points[7].time_offset_s == want.points[7].time_offset_s);
    }
    imus += std::holds_alternative<ImuSample>(*m);
    if (const auto* o = std::get_if<OdometryPose>(&*m)) {
      ++odoms;
      CHECK(o->T_odom_robot.translation().x() == Approx(0.5 * (toSeconds(o->stamp) - 1.0)));
      CHECK(o->linear_velocity_m_s.x() == 0.5);
    }
  }
  CHECK(scans == 21);
  CHECK(imus == 201);
  CHECK(odoms == 101);
  CHECK(source.error().empty());
}

TEST_CASE("a ROS 2 bag: several candidates need --topic, a missing or mistyped topic and a non-CDR channel are named") {
  REQUIRE_NODE();
  tslam::test::TempDir dir;
  writeRobotBag(dir, dir / "two.mcap", true);
  const auto bag = dir / "two.mcap";
  CHECK_THROWS_WITH(BagSource(bag), Contains("2 sensor_msgs/msg/PointCloud2 topics") && Contains("/points_filtered") &&
                                        Contains("--topic lidar=NAME"));
  BagConfig chosen;
  chosen.topics[TopicKind::lidar] = "/points_filtered";
  CHECK(BagSource(bag, chosen).layout().used.at(TopicKind::lidar).topic == "/points_filtered");
  chosen.topics[TopicKind::lidar] = "/velodyne_points";
  CHECK_THROWS_WITH(BagSource(bag, chosen), Contains("--topic lidar=/velodyne_points: no such topic") &&
                                                Contains("/points (sensor_msgs/msg/PointCloud2)"));
  chosen.topics[TopicKind::lidar] = "/battery";
  CHECK_THROWS_WITH(BagSource(bag, chosen), Contains("/battery is a my_msgs/msg/Battery, not a sensor_msgs/msg/PointCloud2"));

  // The bag of our own field log's kind is pointed at --bag the other way round.
  CHECK_THROWS_WITH(log::ReplaySource(bag), Contains("no tunnelslam sensor channel") && Contains("run --bag"));

  tslam::test::TempDir json_dir;
  BagPlan plan(json_dir.path());
  plan.channel("/scan", "sensor_msgs/msg/LaserScan", {}, "json");
  const std::string text = R"({"ranges": [1, 2]})";
  plan.rawMessage("/scan", 0, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
  plan.write(json_dir / "json.mcap");
  CHECK_THROWS_WITH(BagSource(json_dir / "json.mcap"),
                    Contains("topic /scan") && Contains("channel ") && Contains("encoding 'json'"));
  tslam::test::TempDir none_dir;
  BagPlan only_imu(none_dir.path());
  only_imu.channel("/battery", "my_msgs/msg/Battery", "float32 voltage");
  only_imu.message("/battery", 0, {{"voltage", 1.0}});
  only_imu.write(none_dir / "none.mcap");
  CHECK_THROWS_WITH(BagSource(none_dir / "none.mcap"),
                    Contains("no sensor_msgs/msg/PointCloud2, sensor_msgs/msg/LaserScan or RGB-D camera") &&
                        Contains("/battery (my_msgs/msg/Battery)"));
}

TEST_CASE("a ROS 2 bag cut in a chunk is refused with a pointer to recovery, which keeps every whole chunk") {
  REQUIRE_NODE();
  tslam::test::TempDir dir;
  writeRobotBag(dir, dir / "robot.mcap", false, 16 * 1024);
  const auto size = std::filesystem::file_size(dir / "robot.mcap");
  std::filesystem::copy_file(dir / "robot.mcap", dir / "cut.mcap");
  std::filesystem::resize_file(dir / "cut.mcap", size * 3 / 5);
  CHECK_THROWS_WITH(BagSource(dir / "cut.mcap"), Contains("cut.mcap") && Contains("tunnelslam log recover"));
  const auto report = log::recoverLog(dir / "cut.mcap", dir / "fixed.mcap");
  CHECK(report.chunks > 0);
  BagSource fixed(dir / "fixed.mcap");
  std::size_t messages = 0;
  while (fixed.next()) ++messages;
  CHECK(messages > 100);
  CHECK(messages < 201 + 101 + 21);

  // A chunk corrupt inside a whole file: what comes before it is served, then the error.
  std::string bytes = tslam::test::readFile(dir / "robot.mcap");
  const auto chunks = log::McapReader(dir / "robot.mcap").chunkIndexes();
  REQUIRE(chunks.size() > 4);
  const std::size_t in_records = chunks[chunks.size() / 2].chunk_start_offset + 200;  // past the chunk's header
  bytes[in_records] = static_cast<char>(bytes[in_records] ^ 0x55);
  tslam::test::writeFile(dir / "corrupt.mcap", bytes);
  BagSource corrupt(dir / "corrupt.mcap");
  std::size_t served = 0;
  while (corrupt.next()) ++served;
  CHECK(served > 0);
  CHECK(served < 201 + 101 + 21);
  CHECK_THAT(corrupt.error(), Contains("corrupt.mcap") && Contains("chunk at offset"));
}

TEST_CASE("tunnelslam run: --replay on a ROS 2 bag points at --bag, --bag names a missing topic, --topic is checked") {
  REQUIRE_NODE();
  tslam::test::TempDir dir;
  writeRobotBag(dir, dir / "robot.mcap");
  using tslam::test::quoted;
  const auto replay = tslam::test::runTunnelslam("run --replay " + quoted(dir / "robot.mcap") + " --no-export --out " +
                                                 quoted(dir / "r1"));
  CHECK(replay.exit_code == 1);
  CHECK_THAT(replay.err, Contains("no tunnelslam sensor channel") && Contains("tunnelslam run --bag"));
  const auto missing = tslam::test::runTunnelslam("run --bag " + quoted(dir / "robot.mcap") +
                                                  " --topic imu=/imu/data --no-export --out " + quoted(dir / "r2"));
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.err, Contains("--topic imu=/imu/data: no such topic") && Contains("/imu (sensor_msgs/msg/Imu)"));
  const auto bad = tslam::test::runTunnelslam("run --bag " + quoted(dir / "robot.mcap") + " --topic camera=/x");
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.err, Contains("KIND=NAME"));
}
