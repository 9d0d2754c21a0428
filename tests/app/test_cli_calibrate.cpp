// tunnelslam calibrate handeye | tracker on small synthetic inputs: the
// printed block is a configuration the loader accepts and holds the known
// extrinsic; bad inputs exit 1 naming the file or field; usage errors exit 2.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "test_support.hpp"
#include "tslam/geometry/rotation.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/estimation/calibration/motion_pairs.hpp"
#include "tslam/estimation/calibration/synthetic_tracker.hpp"
#include "tslam/estimation/ekf.hpp"

namespace app = tslam::app;
namespace cal = tslam::estimation::calibration;
using Catch::Matchers::Contains;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  return tslam::geometry::poseFromXyzRpy({x, y, z, roll, pitch, yaw});
}

// The LIDAR mounting to recover (the default configuration says 0.25, 0, 0.75, yaw -90).
Eigen::Isometry3d trueExtrinsic() { return pose(0.27, -0.015, 0.71, 1.0 * kDeg, -0.6 * kDeg, -88.5 * kDeg); }

using tslam::test::quoted;

// A robot that drives and turns both ways (planar: flat floor; otherwise it
// also rolls, pitches and climbs as on ramps), its reference poses and the
// sensor's poses T_world_sensor = T_world_robot * M, 0.5 mm / 0.01 deg noise.
struct Drive {
  app::eval::Trajectory reference, sensor;
};

Drive drive(int poses, bool planar, double t0_s = 0.0) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Drive d;
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
  for (int i = 0; i < poses; ++i) {
    const double tilt = planar ? 0.0 : 12.0 * kDeg * u(rng);
    const Eigen::Isometry3d step =
        pose(0.4, 0.05 * u(rng), planar ? 0.0 : 0.05 * u(rng), tilt, -tilt, 30.0 * kDeg * u(rng));
    if (i > 0) T_world_robot = T_world_robot * step;
    const tslam::hal::Time t = tslam::hal::timeFromSeconds(t0_s + 0.5 * i);
    d.reference.push_back({t, cal::withPoseNoise(T_world_robot, 0.0005, 0.01, rng)});
    d.sensor.push_back({t, cal::withPoseNoise(T_world_robot * trueExtrinsic(), 0.0005, 0.01, rng)});
  }
  return d;
}

void writeDrive(const TempDir& dir, const Drive& d) {
  app::eval::writeTumTrajectory(dir / "reference.tum", d.reference);
  app::eval::writeTumTrajectory(dir / "sensor.tum", d.sensor);
}

std::string handEyeArgs(const TempDir& dir) {
  return "calibrate handeye --min-pair-m 0.3 --min-pair-deg 5 --reference " + quoted(dir / "reference.tum") +
         " --sensor-poses " + quoted(dir / "sensor.tum");
}

double rotationErrorDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

// The printed block is a configuration file: `config --check` accepts it and
// the loader gives back the extrinsic.
Eigen::Isometry3d loadedExtrinsic(const TempDir& dir, const std::string& yaml) {
  tslam::test::writeFile(dir / "calibrated.yaml", yaml);
  const auto check = runTunnelslam("config --check " + quoted(dir / "calibrated.yaml"));
  INFO(yaml << check.err);
  REQUIRE(check.exit_code == 0);
  return app::toIsometry(app::loadConfig(dir / "calibrated.yaml").pipeline.lidar_extrinsic);
}

void writeTrackerCsv(const std::filesystem::path& path, const std::vector<cal::LabelledPoint>& points) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "label,x,y,z\n";
  for (const auto& p : points)
    csv << p.label << "," << p.p_tracker.x() << "," << p.p_tracker.y() << "," << p.p_tracker.z() << "\n";
  tslam::test::writeFile(path, csv.str());
}

cal::SyntheticTrackerSurvey trackerSurvey() {
  cal::SyntheticTrackerSurvey s;
  s.T_tracker_robot = pose(2.0, 1.0, -0.3, 0.1 * kDeg, 0.2 * kDeg, 20.0 * kDeg);
  s.T_robot_sensor = trueExtrinsic();
  return s;
}

std::string trackerArgs(const std::filesystem::path& csv) {
  return "calibrate tracker " + quoted(csv) +
         " --robot-origin-offset -0.30 --robot-radius 0.03 --sensor-radius 0.05165";
}

}  // namespace

TEST_CASE("calibrate handeye on sensor poses prints a block the config loader accepts") {
  TempDir dir;
  writeDrive(dir, drive(60, false));
  const auto run = runTunnelslam(handEyeArgs(dir) + " --out " + quoted(dir / "out.yaml"));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("# tunnelslam calibrate handeye: 59 pairs used, 0 rejected of 59"));
  CHECK_THAT(run.out, !Contains("NOT EXCITED"));
  CHECK(tslam::test::readFile(dir / "out.yaml") == run.out);
  const Eigen::Isometry3d M = loadedExtrinsic(dir, run.out);
  CHECK((M.translation() - trueExtrinsic().translation()).norm() < 0.002);
  CHECK(rotationErrorDeg(M, trueExtrinsic()) < 0.02);
}

TEST_CASE("calibrate handeye on planar motion keeps the configured vertical offset and says so") {
  TempDir dir;
  writeDrive(dir, drive(60, true));
  tslam::test::writeFile(dir / "robot.yaml",
                         "pipeline:\n  lidar_extrinsic:\n    xyz_m: [0.25, 0.0, 0.80]\n"
                         "    rpy_deg: [0.0, 0.0, -90.0]\n");
  const auto run = runTunnelslam(handEyeArgs(dir) + " --config " + quoted(dir / "robot.yaml"));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("NOT EXCITED by the motions: translation along robot z (vertical offset)"));
  CHECK_THAT(run.out, Contains("planar driving"));
  const Eigen::Isometry3d M = loadedExtrinsic(dir, run.out);
  CHECK(M.translation().z() == Approx(0.80).margin(1e-5));  // the configured value, printed to 5 decimals
  CHECK((M.translation() - trueExtrinsic().translation()).head<2>().norm() < 0.002);
  CHECK(rotationErrorDeg(M, trueExtrinsic()) < 0.05);
}

TEST_CASE("calibrate handeye errors name what is wrong") {
  TempDir dir;
  SECTION("too few pairs") {
    writeDrive(dir, drive(8, false));
    const auto run = runTunnelslam(handEyeArgs(dir));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("only 7 usable motion pair(s) of 7") && Contains("at least 10"));
  }
  SECTION("timestamps that do not overlap") {
    Drive d = drive(30, false);
    d.sensor = drive(30, false, 100.0).sensor;
    writeDrive(dir, d);
    const auto run = runTunnelslam(handEyeArgs(dir));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("timestamps do not overlap") && Contains("[0.000, 14.500] s") &&
                            Contains("[100.000, 114.500] s"));
  }
  SECTION("a missing reference file") {
    writeDrive(dir, drive(30, false));
    const auto run = runTunnelslam("calibrate handeye --reference " + quoted(dir / "nope.tum") + " --sensor-poses " +
                                   quoted(dir / "sensor.tum"));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains((dir / "nope.tum").string()));
  }
  SECTION("a bad line in the reference names the file and line") {
    writeDrive(dir, drive(30, false));
    std::ofstream(dir / "reference.tum", std::ios::app) << "31.0 1 2 three 0 0 0 1\n";
    const auto run = runTunnelslam(handEyeArgs(dir));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("reference.tum:32"));
  }
  SECTION("a cloud not named by its stamp") {
    writeDrive(dir, drive(30, false));
    std::filesystem::create_directory(dir / "clouds");
    tslam::test::writeFile(dir / "clouds" / "sweep_a.ply", "ply\n");
    const auto run = runTunnelslam("calibrate handeye --reference " + quoted(dir / "reference.tum") + " --clouds " +
                                   quoted(dir / "clouds"));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("sweep_a.ply") && Contains("not a stamp in seconds"));
  }
}

TEST_CASE("calibrate tracker prints a block the config loader accepts") {
  TempDir dir;
  const cal::SyntheticTrackerSurvey survey = trackerSurvey();
  writeTrackerCsv(dir / "points.csv", survey.measure());
  const auto run = runTunnelslam(trackerArgs(dir / "points.csv"));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Contains("robot_circle") && Contains("sensor_circle") && Contains("radius"));
  const Eigen::Isometry3d M = loadedExtrinsic(dir, run.out);
  // 50 um tracker noise: tenths of a mm and hundredths of a degree, within
  // the 5-decimal / 4-decimal printing.
  CHECK((M.translation() - trueExtrinsic().translation()).norm() < 3e-4);
  CHECK(rotationErrorDeg(M, trueExtrinsic()) < 0.1);
}

TEST_CASE("calibrate tracker errors name the file, label and line") {
  TempDir dir;
  auto points = trackerSurvey().measure();
  SECTION("a mislabelled point") {
    std::size_t line = 0;
    for (auto& p : points)
      if (p.label == "sensor_circle") {
        p.label = "robot_plane";
        line = p.line;
        break;
      }
    writeTrackerCsv(dir / "points.csv", points);
    const auto run = runTunnelslam(trackerArgs(dir / "points.csv"));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("points.csv") && Contains("'robot_plane'") &&
                            Contains("line " + std::to_string(line)) && Contains("mislabelled"));
  }
  SECTION("a malformed line") {
    writeTrackerCsv(dir / "points.csv", points);
    std::ofstream(dir / "points.csv", std::ios::app) << "robot_plane,1.0,2.0\n";
    const auto run = runTunnelslam(trackerArgs(dir / "points.csv"));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("points.csv:" + std::to_string(points.size() + 2)) && Contains("label,x,y,z"));
  }
  SECTION("a missing file") {
    const auto run = runTunnelslam(trackerArgs(dir / "none.csv"));
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Contains("none.csv") && Contains("cannot open"));
  }
}

TEST_CASE("calibrate usage errors exit 2, --help exits 0") {
  TempDir dir;
  writeDrive(dir, drive(12, false));
  CHECK(runTunnelslam("calibrate").exit_code == 2);
  const auto neither = runTunnelslam("calibrate handeye --reference " + quoted(dir / "reference.tum"));
  CHECK(neither.exit_code == 2);
  CHECK_THAT(neither.err, Contains("--clouds") && Contains("--sensor-poses"));
  CHECK(runTunnelslam(handEyeArgs(dir) + " --clouds " + quoted(dir.path())).exit_code == 2);
  CHECK(runTunnelslam(handEyeArgs(dir) + " --kernel quadratic").exit_code == 2);
  CHECK(runTunnelslam("calibrate handeye --sensor-poses " + quoted(dir / "sensor.tum")).exit_code ==
        2);  // no --reference
  const auto help = runTunnelslam("calibrate handeye --help");
  CHECK(help.exit_code == 0);
  CHECK_THAT(help.out, Contains("--reference") && Contains("--merge") && Contains("--sensor-poses"));
  const auto tracker_help = runTunnelslam("calibrate tracker --help");
  CHECK(tracker_help.exit_code == 0);
  CHECK_THAT(tracker_help.out, Contains("--millimetres"));
}
