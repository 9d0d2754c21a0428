// The local map of scan-to-map registration: its voxels, its reach, the
// adaptive correspondence distance, and a drive down a corridor matched scan
// to map.
#include <algorithm>
#include <catch2/catch.hpp>

#include "tslam/registration/local_map.hpp"
#include "tslam/registration/scan_to_map.hpp"
#include "tslam/registration/se3.hpp"
#include "tslam/registration/synthetic.hpp"

using namespace tslam::registration;

namespace {

Eigen::Isometry3d at(double x, double y, double z, double yaw_rad = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << x, y, z;
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

}  // namespace

TEST_CASE("a local map keeps a few points per voxel and forgets what is out of reach") {
  LocalMapConfig config;
  config.voxel_m = 1.0;
  config.max_points_per_voxel = 3;
  config.max_distance_m = 10.0;
  LocalMap map(config);
  // Five points in one voxel: the first three are kept.
  std::vector<Eigen::Vector3f> same_voxel;
  for (int i = 0; i < 5; ++i) same_voxel.emplace_back(0.1f * static_cast<float>(i), 0.5f, 0.5f);
  map.add(same_voxel, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero());
  CHECK(map.size() == 3);
  CHECK(map.voxels() == 1);
  // Placed by T_map_cloud, and points beyond the reach of the origin are not added.
  map.add({Eigen::Vector3f(0.5f, 0.5f, 0.5f), Eigen::Vector3f(20.0f, 0.0f, 0.0f)}, at(5, 0, 0), Eigen::Vector3d::Zero());
  CHECK(map.size() == 4);
  const PointCloud in_map = map.pointsIn(Eigen::Isometry3d::Identity());
  CHECK(std::count_if(in_map.positions.begin(), in_map.positions.end(),
                      [](const Eigen::Vector3f& p) { return std::abs(p.x() - 5.5f) < 1e-5f; }) == 1);
  // In another frame.
  const PointCloud shifted = map.pointsIn(at(-1, 0, 0));
  CHECK(shifted.positions.front().x() == Approx(in_map.positions.front().x() - 1.0));
  // The robot moves on 12 m: the voxel at the origin is dropped, the one at 5.5 m kept.
  map.add({}, Eigen::Isometry3d::Identity(), Eigen::Vector3d(12, 0, 0));
  CHECK(map.size() == 1);
  map.clear();
  CHECK(map.empty());
  config.voxel_m = 0.0;
  CHECK_THROWS_WITH(LocalMap(config), Catch::Contains("voxel_m"));
}

TEST_CASE("the adaptive threshold is three sigma of the deviations from the prediction, clamped") {
  AdaptiveThresholdConfig config;
  config.initial_m = 0.5, config.min_m = 0.05, config.max_m = 2.0, config.max_range_m = 40.0;
  config.min_motion_m = 0.1;
  AdaptiveThreshold threshold(config);
  CHECK(threshold.threshold_m() == Approx(0.5));
  threshold.update(at(0.3, 0, 0), 0.01);  // standing still: no information
  CHECK(threshold.samples() == 0);
  threshold.update(at(0.02, 0, 0), 1.0);
  threshold.update(at(0.0, 0.02, 0), 1.0);
  CHECK(threshold.threshold_m() == Approx(0.06));
  // A rotation counts at the range: 0.001 rad at 40 m is 4 cm.
  AdaptiveThreshold rotated(config);
  rotated.update(at(0, 0, 0, 0.001), 1.0);
  CHECK(rotated.threshold_m() == Approx(0.12).epsilon(1e-3));
  AdaptiveThreshold small(config);
  small.update(Eigen::Isometry3d::Identity(), 1.0);
  CHECK(small.threshold_m() == Approx(0.05));
}

TEST_CASE("scan to map down a corridor: across the axis each scan lands where it was, along it the guess is kept") {
  // A corridor scanned every 1 m; the guess each time is the true step with
  // 5 cm along the axis, 3 cm across, 2 cm up and 0.3 deg of yaw error. The
  // walls and the map take out what they see; the axis is degenerate (a few
  // features constrain it too weakly), so solution remapping keeps the guess
  // there, as it does for any other ICP match.
  synthetic::ScanConfig scan;
  scan.spacing_m = 0.15, scan.noise_m = 0.005, scan.range_m = 20.0;
  SamplingConfig sampling;
  sampling.voxel_m = 0.2;
  NormalConfig normals;
  IcpConfig icp;
  icp.min_target_planarity = 0.3;
  // The axis's eigenvalue here is 0.005-0.010, the next one 0.30: flagged
  // with a margin on both sides (the default 0.01 would be a coin toss).
  icp.degeneracy_threshold = 0.05;
  ScanToMapConfig config;
  config.threshold.initial_m = 0.5;
  ScanToMap odometry(config, icp, normals);
  Eigen::Isometry3d T_map_previous = at(-20, 0, 1.0);
  double worst_across_m = 0.0, worst_deg = 0.0, worst_axis_off_guess_m = 0.0;
  int degenerate = 0;
  for (int k = 0; k < 16; ++k) {
    const Eigen::Isometry3d T_world_sensor = at(-20.0 + k, 0.3 * std::sin(0.4 * k), 1.0, 0.02 * std::sin(0.3 * k));
    scan.seed = static_cast<std::uint64_t>(k + 1);
    const PreparedCloud cloud = PreparedCloud::build(
        synthetic::corridorScan(80.0, 4.0, 3.0, true, T_world_sensor, scan), sampling, normals);
    if (odometry.ready()) {
      const Eigen::Isometry3d T_true = T_map_previous.inverse() * T_world_sensor;
      const Eigen::Isometry3d guess = T_true * at(0.05, -0.03, 0.02, 0.3 * M_PI / 180);
      const RegistrationResult r = odometry.align(cloud, T_map_previous, guess, std::nullopt);
      REQUIRE(r.ok());
      degenerate += r.degenerate();
      const Eigen::Isometry3d off = T_true.inverse() * r.T_target_source;  // the error in the scan's frame
      worst_across_m = std::max(worst_across_m, off.translation().tail<2>().norm());
      worst_axis_off_guess_m = std::max(worst_axis_off_guess_m, std::abs(off.translation().x() - 0.05));
      worst_deg = std::max(worst_deg, poseError(r.T_target_source, T_true).rotation_deg);
      odometry.updateThreshold(guess, r.T_target_source);
      T_map_previous = T_map_previous * r.T_target_source;
    }
    odometry.insert(cloud, T_map_previous, Eigen::Vector3d::Zero());
  }
  INFO("worst step error across the axis " << worst_across_m << " m, " << worst_deg << " deg; along it "
                                           << worst_axis_off_guess_m << " m off the guess's; threshold "
                                           << odometry.threshold_m());
  CHECK(degenerate == 15);
  CHECK(worst_across_m < 0.005);  // the guess was 3.6 cm off across the axis
  CHECK(worst_deg < 0.05);        // ...and 0.3 deg in yaw
  CHECK(worst_axis_off_guess_m < 0.005);
  // The threshold followed the guesses' error (6.3 cm + 0.3 deg at 40 m: 0.27 m; 3 sigma: 0.8 m).
  CHECK(odometry.threshold_m() > 0.5);
  CHECK(odometry.threshold_m() < 1.0);
  // After 15 steps: across the axis and in yaw still where it was.
  const Eigen::Isometry3d T_true_end = at(-5, 0.3 * std::sin(6.0), 1.0, 0.02 * std::sin(4.5));
  const Eigen::Isometry3d end_off = T_true_end.inverse() * T_map_previous;
  CHECK(end_off.translation().tail<2>().norm() < 0.02);
  CHECK(poseError(T_map_previous, T_true_end).rotation_deg < 0.1);
}
