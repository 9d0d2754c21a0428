// tunnelslam calibrate handeye | tracker: the YAML block on synthetic inputs
// with a known extrinsic (sensor poses, clouds matched by our ICP, tracker
// points), the unexcited-direction report, and bad inputs.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <regex>
#include <sstream>

#include "test_support.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/synthetic.hpp"

namespace reg = tslam::registration;
using Catch::Matchers::Contains;
using tslam::test::runTunnelslam;
using tslam::test::TempDir;
using tslam::test::writeFile;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

// The default configuration's LIDAR mounting is (0.25, 0, 0.75), yaw -90:
// the truth here is 2-4 cm and 1.5 deg away from it.
Eigen::Isometry3d trueExtrinsic() { return pose(0.27, 0.03, 0.73, 1.0 * kDeg, -0.5 * kDeg, -91.5 * kDeg); }

std::string tumLine(double t, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  std::ostringstream line;
  line.precision(10);
  line << t << " " << T.translation().x() << " " << T.translation().y() << " " << T.translation().z() << " " << q.x()
       << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  return line.str();
}

// A robot turning both ways while it drives (planar: flat floor, yaw only;
// else also rolling/pitching and climbing, like ramps).
Eigen::Isometry3d robotPose(int k, bool planar) {
  const double s = 0.5 * k;
  const double tilt = planar ? 0.0 : 8.0 * kDeg;
  return pose(1.5 * std::sin(0.4 * s), 1.0 * std::sin(0.7 * s), planar ? 0.0 : 0.2 * std::sin(0.5 * s),
              tilt * std::sin(0.9 * s), tilt * std::cos(0.6 * s), 1.2 * std::sin(0.3 * s) + 0.1 * s);
}

void writePoseFiles(const TempDir& dir, int count, bool planar, double sensor_time_offset_s = 0.0) {
  std::string reference, sensor;
  for (int k = 0; k < count; ++k) {
    reference += tumLine(k, robotPose(k, planar));
    sensor += tumLine(k + sensor_time_offset_s, robotPose(k, planar) * trueExtrinsic());
  }
  writeFile(dir / "reference.tum", reference);
  writeFile(dir / "sensor.tum", sensor);
}

// xyz_m and rpy_deg from the printed block.
std::pair<Eigen::Vector3d, Eigen::Vector3d> parseBlock(const std::string& out) {
  const std::regex xyz(R"(xyz_m: \[([-0-9.e]+), ([-0-9.e]+), ([-0-9.e]+)\])");
  const std::regex rpy(R"(rpy_deg: \[([-0-9.e]+), ([-0-9.e]+), ([-0-9.e]+)\])");
  std::smatch a, b;
  REQUIRE(std::regex_search(out, a, xyz));
  REQUIRE(std::regex_search(out, b, rpy));
  return {{std::stod(a[1]), std::stod(a[2]), std::stod(a[3])}, {std::stod(b[1]), std::stod(b[2]), std::stod(b[3])}};
}

std::string handeye(const TempDir& dir, const std::string& extra = "") {
  return "calibrate handeye --reference '" + (dir / "reference.tum").string() + "' --sensor-poses '" +
         (dir / "sensor.tum").string() + "' " + extra;
}

}  // namespace

TEST_CASE("calibrate handeye from sensor poses prints the lidar_extrinsic block") {
  TempDir dir;
  writePoseFiles(dir, 60, false);
  const auto r = runTunnelslam(handeye(dir, "--out '" + (dir / "extrinsic.yaml").string() + "'"));
  INFO(r.err << r.out);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("pipeline:\n  lidar_extrinsic:"));
  CHECK_THAT(r.out, Contains("pairs used"));
  CHECK_THAT(r.out, !Contains("NOT EXCITED"));
  const auto [xyz, rpy] = parseBlock(r.out);
  CHECK((xyz - trueExtrinsic().translation()).norm() < 1e-4);
  CHECK(rpy.x() == Approx(1.0).margin(1e-3));
  CHECK(rpy.y() == Approx(-0.5).margin(1e-3));
  CHECK(rpy.z() == Approx(-91.5).margin(1e-3));
  CHECK(tslam::test::readFile(dir / "extrinsic.yaml") == r.out);
}

TEST_CASE("calibrate handeye on planar motion keeps the configured vertical offset and says so") {
  TempDir dir;
  writePoseFiles(dir, 60, true);
  const auto r = runTunnelslam(handeye(dir, "--sensor camera"));
  INFO(r.err << r.out);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("camera_extrinsic:"));
  CHECK_THAT(r.out, Contains("NOT EXCITED") && Contains("vertical offset") && Contains("kept the configured value"));
  const auto [xyz, rpy] = parseBlock(r.out);
  CHECK(xyz.z() == Approx(0.55).margin(1e-5));  // the default camera_extrinsic z
  CHECK(std::abs(xyz.x() - 0.27) < 1e-3);
  CHECK(std::abs(xyz.y() - 0.03) < 1e-3);
}

TEST_CASE("calibrate handeye from clouds matched by ICP recovers the mounting") {
  TempDir dir;
  std::filesystem::create_directory(dir / "clouds");
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.12;
  scan.noise_m = 0.002;
  std::string reference;
  for (int k = 0; k < 16; ++k) {  // in place turns and short drives in a 10 x 8 m room
    const Eigen::Isometry3d T_world_robot =
        pose(0.8 * std::sin(0.5 * k), 0.6 * std::cos(0.7 * k), 0.0, 0.0, 0.0, 0.5 * std::sin(0.9 * k) + 0.2 * k);
    reference += tumLine(10.0 + k, T_world_robot);
    scan.seed = static_cast<std::uint64_t>(k + 1);
    const auto cloud = reg::synthetic::roomScan({10, 8, 3}, T_world_robot * trueExtrinsic(), scan);
    reg::writeCloud(dir / "clouds" / (std::to_string(10 + k) + ".000.ply"), cloud, reg::CloudFormat::PlyBinary);
  }
  writeFile(dir / "reference.tum", reference);
  const auto r = runTunnelslam("calibrate handeye --reference '" + (dir / "reference.tum").string() + "' --clouds '" +
                               (dir / "clouds").string() + "' --voxel 0.1");
  INFO(r.err << r.out);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("15 pairs used"));
  CHECK_THAT(r.out, Contains("vertical offset"));
  const auto [xyz, rpy] = parseBlock(r.out);
  CHECK(std::hypot(xyz.x() - 0.27, xyz.y() - 0.03) < 0.005);
  CHECK(xyz.z() == Approx(0.75).margin(1e-5));
  CHECK(rpy.z() == Approx(-91.5).margin(0.1));
  CHECK(rpy.x() == Approx(1.0).margin(0.1));
}

TEST_CASE("calibrate handeye: timestamps that do not overlap, too few pairs, bad usage") {
  TempDir dir;
  writePoseFiles(dir, 30, false, 1000.0);
  auto r = runTunnelslam(handeye(dir));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("timestamps do not overlap") && Contains("[0.000, 29.000] s") &&
                        Contains("[1000.000, 1029.000] s"));

  writePoseFiles(dir, 8, false);
  r = runTunnelslam(handeye(dir));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("usable motion pair(s) of") && Contains("at least 10"));

  r = runTunnelslam("calibrate handeye --reference '" + (dir / "reference.tum").string() + "'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Contains("exactly one of --clouds and --sensor-poses"));

  writeFile(dir / "sensor.tum", "0 1 2 3 0 0 0 1\n1 1 2 x 0 0 0 1\n");
  r = runTunnelslam(handeye(dir));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("sensor.tum:2"));
}

TEST_CASE("calibrate tracker prints the block and rejects a mislabelled point by line") {
  TempDir dir;
  const Eigen::Isometry3d T_tracker_robot = pose(2.0, 1.0, -0.5, 0.0, 0.0, 30 * kDeg);
  const Eigen::Isometry3d T_tracker_sensor = T_tracker_robot * trueExtrinsic();
  std::string csv = "label,x,y,z\n";
  auto add = [&csv](const std::string& label, const Eigen::Isometry3d& T, const Eigen::Vector3d& p_body) {
    const Eigen::Vector3d p = T * p_body * 1000.0;  // millimetres
    std::ostringstream line;
    line.precision(10);
    line << label << "," << p.x() << "," << p.y() << "," << p.z() << "\n";
    csv += line.str();
  };
  for (const auto& [body, T] : {std::pair{std::string("robot"), T_tracker_robot}, {"sensor", T_tracker_sensor}}) {
    const double z = body == "robot" ? 0.3 : 0.0;
    for (int i = 0; i < 8; ++i) {
      const double a = 2 * std::numbers::pi * i / 8.0;
      add(body + "_plane", T, {0.1 * std::cos(a), 0.1 * std::sin(a), z});
      add(body + "_circle", T, {0.04 * std::cos(a + 0.2), 0.04 * std::sin(a + 0.2), z});
    }
    add(body + "_x_mark", T, {0.08, 0.0, z});
    if (body == "sensor") add("sensor_z_mark", T, {0.0, 0.0, 0.07});
  }
  writeFile(dir / "points.csv", csv);
  const std::string cmd = "calibrate tracker '" + (dir / "points.csv").string() +
                          "' --millimetres --robot-origin-offset -0.3 --robot-radius 0.04";
  auto r = runTunnelslam(cmd);
  INFO(r.err << r.out);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("robot_circle") && Contains("radius 40.000 mm"));
  const auto [xyz, rpy] = parseBlock(r.out);
  CHECK((xyz - trueExtrinsic().translation()).norm() < 1e-5);
  CHECK(rpy.z() == Approx(-91.5).margin(1e-3));

  // Line 20 is the first sensor_circle point; call it a robot plate point.
  const auto first_circle = csv.find("sensor_circle");
  csv.replace(first_circle, std::string("sensor_circle").size(), "robot_plane");
  writeFile(dir / "points.csv", csv);
  r = runTunnelslam(cmd);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("points.csv") && Contains("'robot_plane'") && Contains("line 20"));

  writeFile(dir / "points.csv", "robot_plane,1,2\n");
  r = runTunnelslam(cmd);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Contains("points.csv:1: expected label,x,y,z"));
}

TEST_CASE("calibrate subcommands have help") {
  for (const char* sub : {"calibrate handeye --help", "calibrate tracker --help", "bench calibration --help"}) {
    const auto r = runTunnelslam(sub);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.out, Contains("Usage"));
  }
}
