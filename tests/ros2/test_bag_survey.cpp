// `run --bag` end to end on bags the official libraries wrote: a simulated
// survey as a robot's ROS 2 bag (PointCloud2 with per-point time, Imu, wheel
// Odometry, /tf_static, the site as metadata) scores as the in-process run
// does; a CARMEN log as LaserScan + Odometry gives the trajectory `run
// --carmen` gives.
#include <bzlib.h>

#include <catch2/catch.hpp>

#include "bag_fixtures.hpp"
#include "test_support.hpp"
#include "tslam/app/bag_survey.hpp"
#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/estimation/kinematics.hpp"
#include "tslam/hal/carmen/carmen_source.hpp"
#include "tslam/hal/sim/simulator.hpp"

using namespace tslam;
using namespace tslam::app;
using namespace tslam::test::ros2;

namespace {

std::uint64_t ns(hal::Time t) { return static_cast<std::uint64_t>(t.time_since_epoch().count()); }

// Wheel odometry as a base controller publishes it: the encoders' body
// velocity integrated in the plane, with the nominal wheel radii (the
// controller does not estimate them, as the EKF does from raw ticks).
class WheelIntegrator {
 public:
  explicit WheelIntegrator(const estimation::KinematicsConfig& config) : wheels_(config) {}
  std::optional<hal::OdometryPose> add(const hal::EncoderTicks& ticks) {
    const auto w = wheels_.update(ticks);
    if (!w.velocity) return started_ ? std::nullopt : std::optional(pose(ticks.stamp, Eigen::Vector3d::Zero(), 0.0));
    const double dt = hal::toSeconds(w.velocity->interval);
    const double yaw_mid = yaw_ + 0.5 * w.velocity->yaw_rate_rad_s * dt;
    xy_ += Eigen::Rotation2Dd(yaw_mid) * w.velocity->v_robot.head<2>() * dt;
    yaw_ += w.velocity->yaw_rate_rad_s * dt;
    return pose(ticks.stamp, w.velocity->v_robot, w.velocity->yaw_rate_rad_s);
  }

 private:
  hal::OdometryPose pose(hal::Time stamp, const Eigen::Vector3d& v_robot_m_s, double yaw_rate_rad_s) {
    started_ = true;
    hal::OdometryPose p;
    p.stamp = stamp;
    p.T_odom_robot.translation() << xy_, 0.0;
    p.T_odom_robot.linear() = Eigen::AngleAxisd(yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.linear_velocity_m_s = v_robot_m_s;
    p.angular_velocity_rad_s = {0.0, 0.0, yaw_rate_rad_s};
    p.velocity_known = true;
    return p;
  }
  estimation::WheelOdometry wheels_;
  Eigen::Vector2d xy_ = Eigen::Vector2d::Zero();
  double yaw_ = 0.0;
  bool started_ = false;
};

// The simulator with its encoder ticks replaced by the base controller's
// odometry: the streams a robot's bag holds, served in process.
class ControllerOdometrySource : public hal::MessageSource {
 public:
  explicit ControllerOdometrySource(const Config& config) : sim_(config.sim), wheels_(config.estimation.kinematics) {}
  std::optional<hal::SensorMessage> next() override {
    while (auto m = sim_.next()) {
      const auto* ticks = std::get_if<hal::EncoderTicks>(&*m);
      if (!ticks) return m;
      if (auto pose = wheels_.add(*ticks)) return hal::SensorMessage{*pose};
    }
    return std::nullopt;
  }
  std::vector<hal::StreamHealth> health() const override { return sim_.health(); }
  hal::sim::Simulator& sim() { return sim_; }

 private:
  hal::sim::Simulator sim_;
  WheelIntegrator wheels_;
};

// The bag's clock: the simulator's from 1,000 s on (a zero stamp is "not set").
const hal::Duration kBagEpoch = std::chrono::seconds(1000);

// The simulator's streams as a robot's bag: clouds logged at the sweep's end.
void writeSimulatorBag(const Config& config, const std::filesystem::path& plan_dir, const std::filesystem::path& bag) {
  hal::sim::Simulator sim(config.sim);
  BagPlan plan(plan_dir);
  plan.chunkSize(4 << 20);
  plan.channel("/tf_static", "tf2_msgs/msg/TFMessage");
  plan.channel("/velodyne_points", "sensor_msgs/msg/PointCloud2");
  plan.channel("/imu/data", "sensor_msgs/msg/Imu");
  plan.channel("/wheel/odometry", "nav_msgs/msg/Odometry");
  const hal::log::Metadata site = siteMetadata(simulatorSite(sim));
  plan.metadata(site.name, site.entries);
  plan.message("/tf_static", 0, tfStatic(hal::Time{}, {{"velodyne", sim.T_robot_lidar()}, {"imu_link", sim.T_robot_imu()}}));
  WheelIntegrator wheels(config.estimation.kinematics);
  const auto sweep = hal::fromSeconds(1.0 / config.sim.lidar.rotation_hz);
  while (auto m = sim.next()) {
    if (auto* scan = std::get_if<hal::LidarScan>(&*m)) {
      scan->stamp += kBagEpoch;
      plan.message("/velodyne_points", ns(scan->stamp + sweep), pointCloud2(*scan, "velodyne", plan, true));
    } else if (auto* imu = std::get_if<hal::ImuSample>(&*m)) {
      imu->stamp += kBagEpoch;
      plan.message("/imu/data", ns(imu->stamp), tslam::test::ros2::imu(*imu, "imu_link"));
    } else if (auto* ticks = std::get_if<hal::EncoderTicks>(&*m)) {
      ticks->stamp += kBagEpoch;
      if (const auto o = wheels.add(*ticks))
        plan.message("/wheel/odometry", ns(o->stamp),
                     odometry(o->stamp, o->T_odom_robot, o->linear_velocity_m_s, o->angular_velocity_rad_s));
    }
  }
  plan.write(bag);
}

Config shortRingWithDoors() {
  Config config;
  config.sim.world = "ring";
  config.sim.duration_s = 60.0;  // ~90 m
  config.sim.ring.door_spacing_m = 40.0;
  config.sim.ring.door_spacing_jitter_m = 5.0;
  config.sim.camera.enabled = false;
  config.sim.radiation.enabled = false;
  return config;
}

// The first `count` lines of a bzip2-compressed text file, written to `out`.
void writeExcerpt(const std::filesystem::path& bz2, std::size_t count, const std::filesystem::path& out) {
  BZFILE* file = BZ2_bzopen(bz2.c_str(), "rb");
  REQUIRE(file != nullptr);
  std::string text;
  char buffer[1 << 16];
  for (int n; count > 0 && (n = BZ2_bzread(file, buffer, sizeof buffer)) > 0;)
    for (int i = 0; i < n && count > 0; ++i) {
      text.push_back(buffer[i]);
      count -= buffer[i] == '\n';
    }
  BZ2_bzclose(file);
  tslam::test::writeFile(out, text);
}

// A CARMEN log as a bag: each scan and odometry pose the CarmenSource serves
// (its replay stamps, its order), the laser's mounting in /tf_static.
void writeCarmenBag(const std::filesystem::path& log, const std::filesystem::path& plan_dir,
                    const std::filesystem::path& bag) {
  hal::carmen::CarmenSourceConfig config;
  config.odometry = hal::carmen::CarmenSourceConfig::Odometry::laser_lines;  // as runCarmenSurvey picks for this log
  hal::carmen::CarmenSource source(hal::carmen::readLog(log), config);
  std::vector<const hal::carmen::LaserRecord*> records;
  for (const auto& r : source.log().lasers)
    if (r.slot == config.laser) records.push_back(&r);
  std::stable_sort(records.begin(), records.end(), [](const auto* a, const auto* b) { return a->stamp < b->stamp; });
  BagPlan plan(plan_dir);
  plan.channel("/tf_static", "tf2_msgs/msg/TFMessage");
  plan.channel("/scan", "sensor_msgs/msg/LaserScan");
  plan.channel("/odom", "nav_msgs/msg/Odometry");
  plan.message("/tf_static", 0, tfStatic(hal::Time{}, {{"laser", source.T_robot_laser()}}));
  std::size_t next_scan = 0;
  while (const auto m = source.next()) {
    if (const auto* o = std::get_if<hal::OdometryPose>(&*m)) {
      plan.message("/odom", ns(o->stamp), odometry(o->stamp, o->T_odom_robot, o->linear_velocity_m_s,
                                                   o->angular_velocity_rad_s));
    } else if (std::holds_alternative<hal::LidarScan>(*m)) {
      const hal::carmen::LaserRecord& r = *records.at(next_scan++);
      REQUIRE(r.stamp == hal::stampOf(*m));
      const float max_range = static_cast<float>(std::min(config.no_return_range_m, r.max_range_m.value_or(1e9)));
      const double n = static_cast<double>(r.ranges_m.size());
      plan.message("/scan", ns(r.stamp),
                   {{"header", header(r.stamp, "laser")},
                    {"angle_min", r.start_angle_rad},
                    {"angle_max", r.start_angle_rad + (n - 1) * r.angular_resolution_rad},
                    {"angle_increment", r.angular_resolution_rad},
                    {"time_increment", 0.0},
                    {"scan_time", 0.0},
                    {"range_min", 0.0},
                    // CARMEN drops readings at or beyond the maximum; ROS keeps range_max itself.
                    {"range_max", std::nextafter(max_range, 0.0f)},
                    {"ranges", r.ranges_m},
                    {"intensities", r.remissions}});
    }
  }
  plan.write(bag);
}

}  // namespace

// The in-process reference gets the same information as the bag (the
// controller's odometry, not raw ticks): the difference left is the bag's.
SurveySummary runInProcess(const Config& config, const std::filesystem::path& out_dir) {
  ControllerOdometrySource source(config);
  hal::sim::Simulator& sim = source.sim();
  SurveyInput input;
  input.name = "sim:" + config.sim.world;
  input.source = &source;
  input.site = simulatorSite(sim);  // its start pose and doors, as the bag's tslam.site record
  input.ground_truth = [&sim](hal::Time t) { return sim.T_world_robot(t); };
  SurveyOptions options;
  options.out_dir = out_dir;
  return runSurvey(config, input, options);
}

TEST_CASE("run --bag on a simulated survey's ROS 2 bag scores as the in-process run (GGO within 0.02 m)") {
  if (const auto why = whyNoNode()) TSLAM_SKIP(*why);
  const Config config = shortRingWithDoors();
  tslam::test::TempDir live_dir, bag_dir, plan_dir;
  const SurveySummary live = runInProcess(config, live_dir.path());
  REQUIRE(live.error);

  writeSimulatorBag(config, plan_dir.path(), plan_dir / "survey.mcap");
  SurveyOptions bag_options;
  bag_options.out_dir = bag_dir.path();
  hal::sim::Simulator truth(config.sim);
  BagRunOptions run;
  run.ground_truth = [&truth](hal::Time t) { return truth.T_world_robot(t - kBagEpoch); };
  std::string layout;
  const SurveySummary bag = runBagSurvey(config, plan_dir / "survey.mcap", bag_options, run, &layout);
  INFO(layout << "\nin-process:\n" << formatSummary(live) << "\nbag:\n" << formatSummary(bag));
  CHECK_THAT(layout, Catch::Contains("lidar: /velodyne_points") && Catch::Contains("mounting from /tf_static"));
  REQUIRE(bag.error);
  CHECK(live.doors_anchored >= 1);
  CHECK(bag.doors_anchored == live.doors_anchored);
  CHECK(bag.keyframes == Approx(live.keyframes).margin(0.05 * live.keyframes));
  CHECK(bag.error->at("ggo").rms_m == Approx(live.error->at("ggo").rms_m).margin(0.02));
  CHECK(bag.error->at("ggo").max_m == Approx(live.error->at("ggo").max_m).margin(0.02));
}

TEST_CASE("run --bag on a CARMEN log's LaserScan + Odometry bag gives run --carmen's trajectory within 0.01 m") {
  const auto data = tslam::test::dataDir();
  if (!data || !std::filesystem::exists(*data / "sequences/radish_2d/intel.clf.bz2"))
    TSLAM_SKIP("intel.clf.bz2 not in TSLAM_DATA_DIR (sequences/radish_2d)");
  if (const auto why = whyNoNode()) TSLAM_SKIP(*why);
  tslam::test::TempDir dir, carmen_dir, bag_dir;
  writeExcerpt(*data / "sequences/radish_2d/intel.clf.bz2", 1500, dir / "intel.clf");
  SurveyOptions carmen_options;
  carmen_options.out_dir = carmen_dir.path();
  const Config config;
  runCarmenSurvey(config, dir / "intel.clf", carmen_options);

  writeCarmenBag(dir / "intel.clf", dir.path(), dir / "intel.mcap");
  SurveyOptions bag_options;
  bag_options.out_dir = bag_dir.path();
  std::string layout;
  runBagSurvey(config, dir / "intel.mcap", bag_options, {}, &layout);
  INFO(layout);
  CHECK_THAT(layout, Catch::Contains("laser: /scan") && Catch::Contains("mounting from /tf_static"));
  const auto carmen = eval::readTumTrajectory(carmen_dir / "trajectory_ggo_keyframes.tum");
  const auto bag = eval::readTumTrajectory(bag_dir / "trajectory_ggo.tum");
  REQUIRE(carmen.size() > 20);
  REQUIRE(bag.size() == carmen.size());
  double worst_m = 0.0;
  for (std::size_t i = 0; i < bag.size(); ++i) {
    CHECK(bag[i].stamp == carmen[i].stamp);
    worst_m = std::max(worst_m, (bag[i].T_world_robot.translation() - carmen[i].T_world_robot.translation()).norm());
  }
  INFO("keyframes " << bag.size() << ", largest difference " << worst_m << " m");
  CHECK(worst_m < 0.01);
}
