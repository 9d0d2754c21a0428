// The KITTI odometry metric on trajectories whose answer is known; KITTI
// pose files; scan folders as a LIDAR-only source.
#include <catch2/catch.hpp>

#include "test_support.hpp"
#include "tslam/app/kitti_metric.hpp"
#include "tslam/app/scan_sequence.hpp"
#include "tslam/registration/cloud_io.hpp"

using namespace tslam::app;

namespace {

// 1,000 m straight along x, a frame every metre; the estimate's steps scaled
// by `scale` and turned by `yaw_per_m` each metre.
std::vector<Eigen::Isometry3d> path(double scale, double yaw_per_m) {
  std::vector<Eigen::Isometry3d> poses;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i <= 1000; ++i) {
    poses.push_back(T);
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.translation().x() = scale;
    step.linear() = Eigen::AngleAxisd(yaw_per_m, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T = T * step;
  }
  return poses;
}

}  // namespace

TEST_CASE("KITTI metric: a 1 % scale error is 1 % translation, a yaw drift is its deg/100 m, over 100..800 m") {
  const auto truth = path(1.0, 0.0);
  const kitti::Metric same = kitti::metric(truth, truth);
  // Every 10th frame, each length that still fits: (1000 - L) / 10 starts, L = 100..800.
  CHECK(same.segments == 90 + 80 + 70 + 60 + 50 + 40 + 30 + 20);
  CHECK(same.translation_percent == Approx(0.0).margin(1e-9));
  REQUIRE(same.by_length.size() == 8);

  const kitti::Metric scaled = kitti::metric(truth, path(1.01, 0.0));
  // The first frame beyond L lies at L + 1 m: 1 % of L + 1 m over L.
  for (const auto& e : scaled.by_length) CHECK(e.translation_percent == Approx((e.length_m + 1) / e.length_m).epsilon(1e-6));
  CHECK(scaled.rotation_deg_per_100m == Approx(0.0).margin(1e-9));

  const double yaw_per_m = 0.001;  // 0.1 rad per 100 m = 5.73 deg/100 m
  const kitti::Metric turned = kitti::metric(truth, path(1.0, yaw_per_m));
  // The rotation over a segment is (L + 1) * rate.
  for (const auto& e : turned.by_length)
    CHECK(e.rotation_deg_per_100m == Approx((e.length_m + 1) / e.length_m * 0.1 * 180 / M_PI).epsilon(1e-6));
  CHECK(turned.translation_percent > 0.0);

  CHECK_THROWS_WITH(kitti::metric(truth, std::vector(truth.begin(), truth.end() - 1)),
                    Catch::Contains("1001 ground-truth poses, 1000 estimated"));
  CHECK(kitti::metric(std::vector(truth.begin(), truth.begin() + 50), std::vector(truth.begin(), truth.begin() + 50))
            .segments == 0);
}

TEST_CASE("KITTI poses: 12 numbers a line, round trip, a short line is named by file and line") {
  tslam::test::TempDir dir;
  const auto poses = path(1.0, 0.01);
  kitti::writePoses(dir / "p.txt", poses);
  const auto back = kitti::readPoses(dir / "p.txt");
  REQUIRE(back.size() == poses.size());
  CHECK(back.back().isApprox(poses.back(), 1e-6));
  CHECK_THROWS_WITH(kitti::parsePoses("1 0 0 0 0 1 0 0 0 0 1 0\n1 2 3\n", "x.txt"),
                    Catch::Contains("x.txt:2") && Catch::Contains("got 3"));
  const auto cli = tslam::test::runTunnelslam("eval kitti " + tslam::test::quoted(dir / "p.txt") + " " +
                                              tslam::test::quoted(dir / "p.txt") + " --json");
  CHECK(cli.exit_code == 0);
  CHECK_THAT(cli.out, Catch::Contains("\"translation_percent\": 0.0") || Catch::Contains("\"translation_percent\": 0"));
}


TEST_CASE("a scan folder: PLY/PCD/bin in name order, times from times.txt or the names, bad folders named") {
  tslam::test::TempDir dir;
  tslam::registration::PointCloud cloud;
  cloud.positions = {{1, 2, 3}, {4, 5, 6}};
  cloud.intensities = {7, 8};
  using tslam::registration::CloudFormat;
  tslam::registration::writeCloud(dir / "1700000000.5.pcd", cloud, CloudFormat::PcdBinary);
  tslam::registration::writeCloud(dir / "1700000000.6.ply", cloud, CloudFormat::PlyBinary);
  tslam::registration::writeCloud(dir / "1700000000.7.bin", cloud, CloudFormat::KittiBin);
  const ScanSequence named = folderScans(dir.path());
  REQUIRE(named.scans.size() == 3);
  CHECK(tslam::hal::toSeconds(named.stamps[1]) == Approx(1700000000.6));
  ScanSequenceSource source(named);
  std::size_t n = 0;
  while (const auto m = source.next()) {
    const auto& scan = std::get<tslam::hal::LidarScan>(*m);
    REQUIRE(scan.points.size() == 2);
    CHECK(scan.points[1].y == 5.f);
    CHECK(scan.points[1].intensity == 8.f);
    ++n;
  }
  CHECK(n == 3);

  tslam::test::writeFile(dir / "times.txt", "0.0\n0.1\n");
  CHECK_THROWS_WITH(folderScans(dir.path()), Catch::Contains("times.txt: 2 times for 3 scans"));
  tslam::test::writeFile(dir / "times.txt", "0.0\n0.2\n0.1\n");
  CHECK_THROWS_WITH(folderScans(dir.path()), Catch::Contains("times.txt:3: time goes backwards"));
  std::filesystem::remove(dir / "times.txt");
  tslam::registration::writeCloud(dir / "scan_a.pcd", cloud, CloudFormat::PcdAscii);
  CHECK_THROWS_WITH(folderScans(dir.path()), Catch::Contains("scan_a.pcd") && Catch::Contains("not a time"));
  tslam::test::TempDir empty;
  CHECK_THROWS_WITH(folderScans(empty.path()), Catch::Contains("no scans"));
  CHECK_THROWS_WITH(kittiScans(empty.path()), Catch::Contains("velodyne"));
  tslam::test::writeFile(empty / "calib.txt", "P0: 1 2 3\n");
  CHECK_THROWS_WITH(readCalibTr(empty / "calib.txt"), Catch::Contains("no 'Tr:' line"));
}
