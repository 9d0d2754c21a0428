// The site file: read with file:line errors like the configuration, the
// simulator's world written as one and read back, and the CLI's --site.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "test_support.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/app/site.hpp"

using Catch::Contains;
using namespace tslam::app;

namespace {

constexpr const char* kSite = R"(frame: sps-ring-2026
station:
  xyz_m: [10, -0.3, 0]
  rpy_deg: [0, 0, 90]
doors:
  - id: door-01
    xyz_m: [10, 400, 0.5]
    rpy_deg: [0, 2, 90]
    wall_thickness_m: 0.8
    sigma_position_m: 0.01
    sigma_heading_deg: 0.05
  - id: door-02
    xyz_m: [-200, 780, 0.4]
    rpy_deg: [0, 0, 120]
    wall_thickness_m: 0.6
monitors:
  - id: mon-001
    xyz_m: [12, 150, 1.5]
    reading_uSv_h: 0.25
)";

std::string problemsOf(const std::string& text) {
  try {
    parseSite(text, "site.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  FAIL("no error in:\n" << text);
  return {};
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("a site file gives the station, the doors with their surveyed sigmas and the monitors") {
  const SiteInfo site = parseSite(kSite, "site.yaml");
  CHECK(site.frame == "sps-ring-2026");
  CHECK(site.T_world_start.translation().isApprox(Eigen::Vector3d(10, -0.3, 0)));
  // Yaw 90 deg: the robot's x points along the world's y.
  CHECK((site.T_world_start.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  REQUIRE(site.doors.size() == 2);
  CHECK(site.doors[0].id == "door-01");
  CHECK(site.doors[0].wall_thickness_m == 0.8);
  CHECK(site.doors[0].sigma_position_m == 0.01);
  CHECK(site.doors[0].sigma_heading_deg == 0.05);
  CHECK(site.doors[1].sigma_position_m == 0.0);  // exact unless said
  CHECK(site.doors[1].T_world_door.translation().isApprox(Eigen::Vector3d(-200, 780, 0.4)));
  REQUIRE(site.monitors.size() == 1);
  CHECK(site.monitors[0].id == "mon-001");
  CHECK(site.monitors[0].p_world.isApprox(Eigen::Vector3d(12, 150, 1.5)));
  CHECK(site.monitors[0].reading_uSv_h == 0.25);
  CHECK(describeSite(site) == "frame 'sps-ring-2026': 2 doors, 1 monitor");
}

TEST_CASE("a site file's typo, bad value, missing field or duplicate id is an error naming its file and line") {
  // Line 9 is door-01's wall thickness.
  const std::string typo = problemsOf(replaced(kSite, "wall_thickness_m: 0.8", "wall_thicknes_m: 0.8"));
  CHECK_THAT(typo, Contains("site.yaml:9: unknown key 'doors[0].wall_thicknes_m'"));
  CHECK_THAT(typo, Contains("key 'doors[0].wall_thickness_m': required, missing"));
  CHECK_THAT(problemsOf(replaced(kSite, "wall_thickness_m: 0.6", "wall_thickness_m: -0.6")),
             Contains("site.yaml:15: key 'doors[1].wall_thickness_m': value -0.6 is out of range"));
  CHECK_THAT(problemsOf(replaced(kSite, "xyz_m: [12, 150, 1.5]", "xyz_m: [12, 150]")),
             Contains("site.yaml:18: key 'monitors[0].xyz_m': expected a list of 3 numbers"));
  CHECK_THAT(problemsOf(replaced(kSite, "id: door-02", "id: door-01")),
             Contains("site.yaml:12: key 'doors[1].id': 'door-01' is already the id of line 6"));
  CHECK_THAT(problemsOf(replaced(kSite, "frame: sps-ring-2026\n", "")), Contains("key 'frame': required, missing"));
  CHECK_THAT(
      problemsOf(replaced(kSite, "monitors:\n  - id: mon-001\n    xyz_m: [12, 150, 1.5]\n    reading_uSv_h: 0.25\n",
                          "monitors: 3\n")),
      Contains("site.yaml:16: key 'monitors': expected a list"));
  CHECK_THAT(problemsOf("frame: [\n"), Contains("site.yaml:") && Contains("invalid YAML"));
}

TEST_CASE("the simulator's world written as a site file reads back as the same site") {
  Config config;
  config.sim.duration_s = 10;
  config.sim.ring.door_spacing_m = 150;
  config.sim.ring.circumference_m = 900;
  const tslam::hal::sim::Simulator simulator(config.sim);
  const SiteInfo site = simulatorSite(simulator);
  REQUIRE(site.doors.size() >= 3);
  REQUIRE(site.monitors.size() >= 3);
  CHECK(site.frame == "sim:ring");
  const SiteInfo back = parseSite(siteYaml(site), "written");
  CHECK(sameSite(site, back, 1e-9));
  CHECK((site.doors[1].T_world_door.matrix() - back.doors[1].T_world_door.matrix()).norm() < 1e-9);
  // A door moved by 10 cm is another site.
  SiteInfo moved = back;
  moved.doors[1].T_world_door.translation().x() += 0.1;
  CHECK_FALSE(sameSite(site, moved));
}

TEST_CASE("a configuration's site: key is relative to the configuration file") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "robot.yaml", "site: tunnel/site.yaml\n");
  CHECK(loadConfig(dir / "robot.yaml").site == (dir / "tunnel/site.yaml").string());
  tslam::test::writeFile(dir / "abs.yaml", "site: /etc/tunnelslam/site.yaml\n");
  CHECK(loadConfig(dir / "abs.yaml").site == "/etc/tunnelslam/site.yaml");
}

TEST_CASE("run --site with a typo fails before the survey, naming the file and line") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "site.yaml", replaced(kSite, "reading_uSv_h: 0.25", "reading_uSvh: 0.25"));
  const auto run =
      tslam::test::runTunnelslam("run --quiet --no-export --site " + tslam::test::quoted(dir / "site.yaml") +
                                 " --out " + tslam::test::quoted(dir / "run"));
  CHECK(run.exit_code == 1);
  CHECK_THAT(run.err,
             Contains("invalid site file") && Contains("site.yaml:19: unknown key 'monitors[0].reading_uSvh'"));
}

namespace {

// A CARMEN log of a robot driving 3 m down a 3 m wide corridor: FLASER
// lines (180 beams over 180 degrees) with their odometry.
std::string corridorClf() {
  std::ostringstream clf;
  clf << std::fixed << std::setprecision(3);
  for (int k = 0; k < 60; ++k) {
    const double x = 0.05 * k, t = 0.2 * k;
    clf << "FLASER 180";
    for (int i = 0; i < 180; ++i) {
      const double a = (-90.0 + i) * std::numbers::pi / 180.0;
      const double side = std::abs(std::sin(a)) > 1e-9 ? 1.5 / std::abs(std::sin(a)) : 1e9;
      const double ahead = std::cos(a) > 1e-9 ? (20.0 - x) / std::cos(a) : 1e9;
      clf << ' ' << std::min({side, ahead, 40.0});
    }
    clf << ' ' << x << " 0 0 " << x << " 0 0 " << 1000.0 + t << " host " << t << "\n";
  }
  return clf.str();
}

}  // namespace

TEST_CASE("a CARMEN run without a site anchors nothing, says so, and its field log records no simulated site") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "corridor.clf", corridorClf());
  tslam::test::writeFile(dir / "log.yaml", "log:\n  enabled: true\n  file_name: run.mcap\n");
  const auto run = tslam::test::runTunnelslam(
      "run --quiet --no-export --carmen " + tslam::test::quoted(dir / "corridor.clf") + " --config " +
      tslam::test::quoted(dir / "log.yaml") + " --out " + tslam::test::quoted(dir / "run"));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("site            none"));
  CHECK_FALSE(std::filesystem::exists(dir / "run/site.yaml"));
  CHECK_FALSE(readSite(tslam::hal::log::McapReader(dir / "run/run.mcap")));

  // Given a site, the log records that one.
  tslam::test::writeFile(dir / "site.yaml", kSite);
  const auto with_site = tslam::test::runTunnelslam(
      "run --quiet --no-export --carmen " + tslam::test::quoted(dir / "corridor.clf") + " --config " +
      tslam::test::quoted(dir / "log.yaml") + " --site " + tslam::test::quoted(dir / "site.yaml") + " --out " +
      tslam::test::quoted(dir / "run2"));
  INFO(with_site.out << with_site.err);
  REQUIRE(with_site.exit_code == 0);
  CHECK_THAT(with_site.out, Contains("frame 'sps-ring-2026': 2 doors, 1 monitor"));
  const auto recorded = readSite(tslam::hal::log::McapReader(dir / "run2/run.mcap"));
  REQUIRE(recorded);
  CHECK(sameSite(*recorded, parseSite(kSite, "site.yaml")));
}

TEST_CASE("the configuration's lists (backends.usb) are read item by item, a bad item named by index and line") {
  const Config c = parseConfig(
      "backends:\n  usb:\n    - {stream: imu, id: \"2639:0300\"}\n    - stream: encoders\n"
      "      id: 1d50:606f\n",
      "robot.yaml");
  REQUIRE(c.backends.usb.size() == 2);
  CHECK(c.backends.usb[1].stream == "encoders");
  CHECK(c.backends.usb[1].id == "1d50:606f");
  try {
    parseConfig("backends:\n  usb:\n    - {stream: imu, id: \"2639:0300\"}\n    - {stream: gps, idd: x}\n",
                "robot.yaml");
    FAIL("accepted");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Contains("robot.yaml:4: key 'backends.usb[1].stream': 'gps' is not one of") &&
                             Contains("robot.yaml:4: unknown key 'backends.usb[1].idd'"));
  }
  CHECK_THAT(toYaml(c), Contains("  usb:\n    - stream: imu\n"));
  const Config back = parseConfig(toYaml(c), "printed");
  REQUIRE(back.backends.usb.size() == 2);
  CHECK(back.backends.usb[0].id == "2639:0300");
}
