// The robot's live path through the CLI, as it runs in the tunnel: the
// simulator plays the robot into the real transports (slcan and Xsens on
// pseudo-terminals, the VLP-16 over UDP loopback) at real rate, and
// `tunnelslam run --config live.yaml --site site.yaml` (a child process)
// anchors at the site's doors, stops cleanly on SIGTERM, resumes with
// --resume; its field log carries the site it was given (a run without one
// records none) and replays to the same graph. The GPIO radiation probe
// needs a GPIO chip, which this machine has not (tests/devices/test_gpio.cpp
// covers it on a mock chip): it is not in the live configuration.
#include <catch2/catch.hpp>
#include <csignal>
#include <nlohmann/json.hpp>
#include <thread>

#include "child_process.hpp"
#include "fake_slcan_adapter.hpp"
#include "live_feed.hpp"
#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "test_support.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/survey.hpp"

using namespace tslam;
using namespace std::chrono_literals;
using Catch::Contains;
using tslam::test::quoted;

namespace {

constexpr double kFirstPart_s = 30.0;  // SIGTERM then; the resumed run gets the rest
constexpr double kSurvey_s = 38.0;
// The feed is real-rate when 99% of its writes are this close to their time.
constexpr double kFeedLateLimit_s = 0.005;

// A short ring with a door every 20 m from chainage ~10: the robot, starting
// at 2 m, passes two in the first part.
hal::sim::SimConfig robotSim() {
  hal::sim::SimConfig c = tslam::test::smallSim(kSurvey_s, true, true, true);
  c.ring.door_spacing_m = 20;
  c.ring.door_spacing_jitter_m = 0;
  c.trajectory.start_chainage_m = 2;
  c.trajectory.stop_interval_s = 0;
  return c;
}

// RMS position error of the keyframes of a trajectory stamped before
// `until_s` of survey time; `t0`: the survey's time zero in the file's clock.
double rmsError(const app::eval::Trajectory& trajectory, const hal::sim::Simulator& truth, hal::Time t0,
                double until_s) {
  double sum2 = 0;
  int n = 0;
  for (const auto& pose : trajectory) {
    const hal::Time t = hal::Time{} + (pose.stamp - t0);
    if (hal::toSeconds(t) >= until_s) continue;
    sum2 += (truth.T_world_robot(t).translation() - pose.T_world_robot.translation()).squaredNorm();
    ++n;
  }
  REQUIRE(n > 10);
  return std::sqrt(sum2 / n);
}

nlohmann::json summaryOf(const std::filesystem::path& run) {
  return nlohmann::json::parse(tslam::test::readFile(run / "summary.json"));
}

// The robot's transports, and `tunnelslam run` on them as the child.
struct LiveRobot {
  tslam::test::PtyPair can, imu;
  int lidar_port = tslam::test::freeUdpPort();

  app::Config config(const hal::sim::SimConfig& sim) const {
    app::Config c;
    c.sim = sim;
    c.backends.encoders = "slcan";
    c.backends.imu = "xsens";
    c.backends.lidar = "vlp16";
    c.backends.can.slcan_port = can.slavePath();
    c.backends.imu_serial.port = imu.slavePath();
    c.backends.vlp16.bind_address = "127.0.0.1";
    c.backends.vlp16.port = lidar_port;
    c.log.enabled = true;
    c.log.file_name = "live-{time}.mcap";
    return c;
  }

  // Starts the run, waits for it to open the CAN adapter and the rest, then
  // plays the survey's [from_s, to_s) and stops the run with SIGTERM.
  // Returns the host time of the part's start, the exit code and how late
  // the feed was (driveRobot).
  struct Part {
    hal::Time t_start;
    int code = -1;
    double feed_late_s = 0.0;
  };
  Part run(const std::vector<std::string>& args, const std::filesystem::path& log,
           const std::vector<hal::SensorMessage>& feed, double from_s, double to_s) {
    tslam::test::ChildProcess child(args, log);
    {
      tslam::test::FakeSlcanAdapter adapter(can);
      for (int i = 0; i < 1000 && !adapter.opened(); ++i) std::this_thread::sleep_for(10ms);
      INFO(tslam::test::readFile(log));
      REQUIRE(adapter.opened());
    }
    std::this_thread::sleep_for(500ms);  // the UDP socket and the IMU's port open beside the CAN adapter
    const auto start = std::chrono::steady_clock::now();
    const hal::Time t_start = hal::SensorClock::now();
    const double late_s = tslam::test::driveRobot(feed, can, imu, lidar_port, start, from_s, to_s);
    std::this_thread::sleep_for(300ms);
    child.signal(SIGTERM);
    const auto code = child.wait(120s);
    INFO(tslam::test::readFile(log));
    REQUIRE(code);
    return {t_start, *code, late_s};
  }
};

std::filesystem::path onlyLog(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".mcap") return e.path();
  FAIL("no field log in " << dir);
  return {};
}

}  // namespace

TEST_CASE(
    "live run through the CLI: anchors at the site's doors like the in-process survey, stops on SIGTERM, resumes, "
    "and its field log records the given site and replays to the same graph") {
  tslam::test::TempDir dir;
  app::Config reference_config;
  reference_config.sim = robotSim();
  reference_config.sim.lidar.output = "scans";
  app::SurveyOptions options;
  options.out_dir = dir / "inprocess";
  const app::SurveySummary reference = app::runSimulatedSurvey(reference_config, options);
  const hal::sim::Simulator robot(robotSim());
  const double reference_rms_m =
      rmsError(app::eval::readTumTrajectory(dir / "inprocess/trajectory_ggo.tum"), robot, hal::Time{}, kFirstPart_s);

  std::vector<hal::SensorMessage> feed;
  for (hal::sim::Simulator s(robotSim()); auto m = s.next();) feed.push_back(std::move(*m));
  app::SiteInfo site = app::simulatorSite(robot);
  site.frame = "test-tunnel";  // the operator's file, not the simulator's world
  app::writeSite(dir / "site.yaml", site);
  LiveRobot live;
  tslam::test::writeFile(dir / "live.yaml", app::toYaml(live.config(robotSim())));
  const std::vector<std::string> run{"run",
                                     "--config",
                                     (dir / "live.yaml").string(),
                                     "--site",
                                     (dir / "site.yaml").string(),
                                     "--out",
                                     (dir / "live").string(),
                                     "--no-export",
                                     "--quiet"};
  const auto [t0, code, feed_late_s] = live.run(run, dir / "live.log", feed, 0.0, kFirstPart_s);
  const std::string out = tslam::test::readFile(dir / "live.log");
  INFO(out << "\nin-process:\n" << app::formatSummary(reference));
  CHECK(code == 130);  // a clean stop by a signal: every output written (docs/formats.md, exit codes)
  const auto summary = summaryOf(dir / "live");
  CHECK(summary["stopped_early"] == true);  // so --resume continues it
  CHECK(summary["doors_anchored"].get<int>() >= 2);
  CHECK_THAT(summary["site"].get<std::string>(), Contains("frame 'test-tunnel'"));
  const auto live_graph = app::eval::readTumTrajectory(dir / "live/trajectory_ggo.tum");
  const double live_rms_m = rmsError(live_graph, robot, t0, 1e9);
  INFO("GGO rms over the first part: in-process " << reference_rms_m << " m, live " << live_rms_m
                                                  << " m; the feed's writes 99% within " << feed_late_s * 1e3
                                                  << " ms of their time");
  // The live run's GGO error is that of the same survey in-process, within
  // the spread of one live run (docs/hardware.md): the encoders (CAN frames
  // carry no time) are stamped on arrival, so each run's odometry carries
  // the scheduler's jitter. A machine too loaded to feed at the sensors'
  // rate (as the emulator, which skips these tests) is not the robot: there
  // the error is only reported.
  if (feed_late_s <= kFeedLateLimit_s)
    CHECK(std::abs(live_rms_m - reference_rms_m) <= 0.1);
  else
    WARN("the feed was late (99th percentile " << feed_late_s * 1e3 << " ms): GGO rms live " << live_rms_m
                                               << " m against " << reference_rms_m << " m in-process, not judged");
  CHECK(std::filesystem::exists(dir / "live/site.yaml"));
  CHECK(std::filesystem::exists(dir / "live/graph.g2o"));

  const auto live_log = onlyLog(dir / "live");
  const auto recorded = app::readSite(hal::log::McapReader(live_log));
  REQUIRE(recorded);
  CHECK(app::sameSite(*recorded, site));

  // The log replays to the live run's graph.
  std::filesystem::copy_file(live_log, dir / "live.mcap");
  const auto replay =
      tslam::test::runTunnelslam("run --quiet --no-export --config " + quoted(dir / "live.yaml") + " --replay " +
                                 quoted(dir / "live.mcap") + " --out " + quoted(dir / "replay"));
  INFO(replay.out << replay.err);
  REQUIRE(replay.exit_code == 0);
  CHECK_THAT(replay.out, Contains("recorded in"));
  const auto replay_graph = app::eval::readTumTrajectory(dir / "replay/trajectory_ggo.tum");
  REQUIRE(replay_graph.size() == live_graph.size());
  double worst_m = 0;
  for (std::size_t i = 0; i < live_graph.size(); ++i)
    worst_m = std::max(
        worst_m, (live_graph[i].T_world_robot.translation() - replay_graph[i].T_world_robot.translation()).norm());
  CHECK(worst_m < 1e-6);

  // The robot goes on: the run resumes from its checkpoint.
  std::vector<std::string> resume = run;
  resume.emplace_back("--resume");
  const auto [t1, code2, late2_s] = live.run(resume, dir / "resume.log", feed, kFirstPart_s, kSurvey_s);
  const std::string resumed = tslam::test::readFile(dir / "resume.log");
  INFO(resumed);
  CHECK(code2 == 130);
  CHECK_THAT(resumed, Contains("resuming segment 0"));
  const auto summary2 = summaryOf(dir / "live");
  CHECK(summary2["segment"].get<int>() == 1);
  CHECK(summary2["keyframes"].get<int>() > 3);
}

TEST_CASE("a live run without a site anchors nothing, says so, and its field log records no site") {
  tslam::test::TempDir dir;
  hal::sim::SimConfig sim = robotSim();
  sim.duration_s = 6;
  std::vector<hal::SensorMessage> feed;
  for (hal::sim::Simulator s(sim); auto m = s.next();) feed.push_back(std::move(*m));
  LiveRobot live;
  tslam::test::writeFile(dir / "live.yaml", app::toYaml(live.config(sim)));
  const auto [t0, code, late_s] = live.run(
      {"run", "--config", (dir / "live.yaml").string(), "--out", (dir / "live").string(), "--no-export", "--quiet"},
      dir / "live.log", feed, 0.0, 6.0);
  const std::string out = tslam::test::readFile(dir / "live.log");
  INFO(out);
  CHECK(code == 130);
  CHECK_THAT(out, Contains("site            none"));
  CHECK(summaryOf(dir / "live")["doors_anchored"].get<int>() == 0);
  CHECK_FALSE(std::filesystem::exists(dir / "live/site.yaml"));
  CHECK_FALSE(app::readSite(hal::log::McapReader(onlyLog(dir / "live"))));
}

TEST_CASE("record from live devices: every configured stream to the field log until SIGTERM, with their health") {
  tslam::test::TempDir dir;
  hal::sim::SimConfig sim = robotSim();
  sim.duration_s = 4;
  std::vector<hal::SensorMessage> feed;
  for (hal::sim::Simulator s(sim); auto m = s.next();) feed.push_back(std::move(*m));
  LiveRobot live;
  tslam::test::writeFile(dir / "live.yaml", app::toYaml(live.config(sim)));
  const auto [t0, code, late_s] =
      live.run({"record", "--config", (dir / "live.yaml").string(), "--out", (dir / "rec").string()}, dir / "rec.log",
               feed, 0.0, 4.0);
  const std::string out = tslam::test::readFile(dir / "rec.log");
  INFO(out);
  CHECK(code == 0);
  CHECK_THAT(out, Contains("until stopped") && Contains("no site") && Contains("0 dropped"));
  // Each stream delivered and none lost its device; after the feed ends
  // they read stale (silent longer than their window) by the time it stops.
  for (const char* stream : {"encoders", "imu", "lidar"}) {
    CHECK_THAT(out, Contains(std::string("health ") + stream + " "));
    CHECK_THAT(out, !Contains(std::string("health ") + stream + " disconnected"));
  }
  CHECK_THAT(out, !Contains(" 0 messages"));
  const hal::log::McapReader log(onlyLog(dir / "rec"));
  CHECK_FALSE(app::readSite(log));
  for (const char* topic : {"/encoders", "/imu", "/lidar"}) {
    const auto* channel = log.channelByTopic(topic);
    INFO(topic);
    REQUIRE(channel != nullptr);
  }
}
