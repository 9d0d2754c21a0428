// tunnelslam register: text and JSON output, --init, errors and usage.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/se3.hpp"
#include "tslam/registration/synthetic.hpp"

namespace reg = tslam::registration;
using Catch::Matchers::Contains;

namespace {

// A room pair whose source is moved by `T_target_source`; returns it.
Eigen::Isometry3d writeRoomPair(const tslam::test::TempDir& dir) {
  const Eigen::Isometry3d T_world_target(Eigen::Translation3d(0, 0, 1.2));
  const Eigen::Isometry3d T_target_source(Eigen::Translation3d(0.3, -0.2, 0.0) *
                                          Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()));
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.15;
  reg::writeCloud(dir / "target.pcd", reg::synthetic::roomScan({9, 7, 3}, T_world_target, scan),
                  reg::CloudFormat::PcdBinary);
  scan.seed = 2;
  reg::writeCloud(dir / "source.ply", reg::synthetic::roomScan({9, 7, 3}, T_world_target * T_target_source, scan),
                  reg::CloudFormat::PlyBinary);
  return T_target_source;
}

std::string paths(const tslam::test::TempDir& dir) {
  return "'" + (dir / "source.ply").string() + "' '" + (dir / "target.pcd").string() + "'";
}

Eigen::Isometry3d matrixOf(const nlohmann::json& rows) {
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m(i, j) = rows.at(i).at(j).get<double>();
  return Eigen::Isometry3d(m);
}

}  // namespace

TEST_CASE("register --json prints the transform and every quality key") {
  tslam::test::TempDir dir;
  const auto truth = writeRoomPair(dir);
  const auto run = tslam::test::runTunnelslam("register " + paths(dir) + " --json --threads 2");
  REQUIRE(run.exit_code == 0);
  const auto j = nlohmann::json::parse(run.out);
  for (const char* key : {"T_target_source", "converged", "iterations", "fitness", "rmse", "degenerate_directions",
                          "preprocess_ms", "register_ms"})
    CHECK(j.contains(key));
  CHECK(j.at("converged").get<bool>());
  CHECK(j.at("degenerate_directions").empty());
  const auto e = reg::poseError(matrixOf(j.at("T_target_source")), truth);
  CHECK(e.translation_m < 0.03);
  CHECK(e.rotation_deg < 0.3);
}

TEST_CASE("register prints a 4x4 matrix that --init reads back") {
  tslam::test::TempDir dir;
  writeRoomPair(dir);
  const auto first = tslam::test::runTunnelslam("register " + paths(dir) + " --voxel 0.3");
  REQUIRE(first.exit_code == 0);
  CHECK_THAT(first.out, Contains("# converged yes"));
  tslam::test::writeFile(dir / "init.txt", first.out);
  const auto again = tslam::test::runTunnelslam("register " + paths(dir) + " --voxel 0.3 --json --init '" +
                                                (dir / "init.txt").string() + "'");
  REQUIRE(again.exit_code == 0);
  CHECK(nlohmann::json::parse(again.out).at("iterations").get<int>() <= 2);
}

TEST_CASE("register reports bad files and usage errors") {
  tslam::test::TempDir dir;
  writeRoomPair(dir);
  tslam::test::writeFile(dir / "broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  auto run = tslam::test::runTunnelslam("register '" + (dir / "broken.ply").string() + "' '" +
                                        (dir / "target.pcd").string() + "'");
  CHECK(run.exit_code == 1);
  CHECK_THAT(run.err, Contains("broken.ply"));
  tslam::test::writeFile(dir / "init.txt", "1 0 0\n");
  run = tslam::test::runTunnelslam("register " + paths(dir) + " --init '" + (dir / "init.txt").string() + "'");
  CHECK(run.exit_code == 1);
  CHECK_THAT(run.err, Contains("init.txt") && Contains("16 numbers"));
  CHECK(tslam::test::runTunnelslam("register " + paths(dir) + " --method magic").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("register only-one.ply").exit_code == 2);
  CHECK(tslam::test::runTunnelslam("register --help").exit_code == 0);
}
