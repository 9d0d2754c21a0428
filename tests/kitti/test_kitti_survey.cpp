// sim --kitti-out, run --kitti and eval kitti end to end on a short simulated survey.
#include <catch2/catch.hpp>

#include "test_support.hpp"
#include "tslam/app/kitti_metric.hpp"

using namespace tslam::app;

TEST_CASE("sim --kitti-out writes a KITTI sequence that run --kitti runs LIDAR-only and eval kitti scores") {
  tslam::test::TempDir dir;
  using tslam::test::quoted;
  // ~120 m of the city (a tunnel is a featureless corridor to scan-to-scan
  // matching alone): one 100 m segment length fits.
  const auto sim = tslam::test::runTunnelslam("sim --world city --duration 80 --out " + quoted(dir / "sim") +
                                              " --kitti-out " + quoted(dir / "seq"));
  REQUIRE(sim.exit_code == 0);
  CHECK_THAT(sim.out, Catch::Contains("scans as a KITTI sequence"));
  CHECK(std::filesystem::exists(dir / "seq" / "velodyne" / "000000.bin"));
  // The simulated VLP-16 is 0.75 m above the floor, not KITTI's 1.73 m.
  tslam::test::writeFile(dir / "kitti.yaml", "pipeline:\n  lidar_extrinsic:\n    xyz_m: [0.25, 0.0, 0.75]\n");
  const auto run = tslam::test::runTunnelslam("run --kitti " + quoted(dir / "seq") + " --config " +
                                              quoted(dir / "kitti.yaml") + " --no-export --quiet --out " +
                                              quoted(dir / "run"));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Catch::Contains("KITTI metric: translation"));
  const auto poses = kitti::readPoses(dir / "run" / "poses_kitti.txt");
  const auto truth = kitti::readPoses(dir / "seq" / "poses.txt");
  REQUIRE(poses.size() == truth.size());
  const kitti::Metric m = kitti::metric(truth, poses);
  REQUIRE(m.segments > 0);
  // Measured: 0.97 %, 2.4 deg/100 m.
  CHECK(m.translation_percent < 2.0);
  CHECK(m.rotation_deg_per_100m < 5.0);
  const auto eval = tslam::test::runTunnelslam("eval kitti " + quoted(dir / "seq" / "poses.txt") + " " +
                                               quoted(dir / "run" / "poses_kitti.txt"));
  CHECK(eval.exit_code == 0);
  CHECK_THAT(eval.out, Catch::Contains("KITTI metric: translation"));
}
