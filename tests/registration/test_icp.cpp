// ICP on synthetic scenes with known transforms: recovery, degeneracy,
// prior fusion, thread-count independence, failures; and the real pair once.
#include <algorithm>
#include <catch2/catch.hpp>
#include <fstream>

#include "test_support.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/registration_config.hpp"
#include "tslam/registration/se3.hpp"
#include "tslam/registration/synthetic.hpp"

namespace reg = tslam::registration;

namespace {

const Eigen::Isometry3d kWorldTarget(Eigen::Translation3d(0.0, 0.0, 1.2));

Eigen::Isometry3d motion(double x, double y, double yaw_deg) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, 0.02) *
                           Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()));
}

struct Scene {
  reg::PreparedCloud source, target;
  Eigen::Isometry3d T_target_source;
};

// target seen from kWorldTarget, source from kWorldTarget * T_target_source.
template <typename Scan>
Scene makeScene(Scan scan, const Eigen::Isometry3d& T_target_source) {
  reg::SamplingConfig sampling;
  sampling.voxel_m = 0.25;
  reg::synthetic::ScanConfig config;
  config.spacing_m = 0.12;
  const reg::PointCloud target = scan(kWorldTarget, config);
  config.seed = 2;
  const reg::PointCloud source = scan(kWorldTarget * T_target_source, config);
  return {reg::PreparedCloud::build(source, sampling, {}), reg::PreparedCloud::build(target, sampling, {}),
          T_target_source};
}

Scene room(const Eigen::Isometry3d& T) {
  return makeScene([](const auto& pose, const auto& c) { return reg::synthetic::roomScan({10, 7, 3}, pose, c); }, T);
}

Scene corridor(bool features, const Eigen::Isometry3d& T) {
  return makeScene(
      [features](const auto& pose, const auto& c) { return reg::synthetic::corridorScan(40, 4, 3, features, pose, c); },
      T);
}

void requireClose(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth, double t_m, double r_deg) {
  const auto e = reg::poseError(estimate, truth);
  INFO("error " << e.translation_m << " m, " << e.rotation_deg << " deg");
  REQUIRE(e.translation_m < t_m);
  REQUIRE(e.rotation_deg < r_deg);
}

}  // namespace

TEST_CASE("ICP recovers a known transform in a room, not degenerate") {
  const Scene s = room(motion(0.4, -0.2, 6.0));
  const auto result = reg::IcpRegistration{}.align(s.source, s.target, Eigen::Isometry3d::Identity());
  REQUIRE(result.ok());
  CHECK(result.converged);
  requireClose(result.T_target_source, s.T_target_source, 0.02, 0.2);
  CHECK(result.fitness > 0.8);
  CHECK(result.rmse_m < 0.03);
  CHECK_FALSE(result.degenerate());
  CHECK(result.eigenvalues.minCoeff() > 0.01);
}

TEST_CASE("ICP recovers a known transform in a corridor with features, not degenerate") {
  const Scene s = corridor(true, motion(0.6, 0.1, 3.0));
  const auto result = reg::IcpRegistration{}.align(s.source, s.target, Eigen::Isometry3d::Identity());
  REQUIRE(result.ok());
  requireClose(result.T_target_source, s.T_target_source, 0.03, 0.2);
  CHECK_FALSE(result.degenerate());
}

TEST_CASE("point-to-point ICP also recovers the room transform") {
  const Scene s = room(motion(0.2, 0.1, 3.0));
  reg::IcpConfig config;
  config.metric = reg::IcpMetric::PointToPoint;
  config.max_iterations = 60;
  const auto result = reg::IcpRegistration(config).align(s.source, s.target, Eigen::Isometry3d::Identity());
  REQUIRE(result.ok());
  requireClose(result.T_target_source, s.T_target_source, 0.05, 0.5);
}

TEST_CASE("a featureless corridor is flagged degenerate along its axis, and the guess is kept there") {
  const Scene s = corridor(false, motion(0.8, 0.1, 2.0));
  const auto result = reg::IcpRegistration{}.align(s.source, s.target, Eigen::Isometry3d::Identity());
  REQUIRE(result.ok());
  REQUIRE(result.degenerate_directions.size() == 1);
  const reg::Vector6d axis = result.degenerate_directions[0];
  CHECK(std::abs(axis[0]) > 0.99);  // translation along x, the corridor axis
  // Observable parts recovered; along the axis the identity guess is kept.
  const Eigen::Isometry3d residual = s.T_target_source.inverse() * result.T_target_source;
  CHECK(std::abs(residual.translation().x() + 0.8) < 0.05);
  CHECK(std::abs(residual.translation().y()) < 0.03);
  CHECK(reg::poseError(residual, Eigen::Isometry3d(Eigen::Translation3d(residual.translation()))).rotation_deg < 0.3);
}

TEST_CASE("the prior holds along the degenerate direction") {
  const Scene s = corridor(false, motion(0.8, 0.1, 2.0));
  // The EKF increment: 5 cm off along the axis, 0.1 m / 0.1 rad standard deviation.
  const reg::MotionPrior prior{s.T_target_source * Eigen::Translation3d(0.05, 0, 0), reg::Matrix6d::Identity() * 100};
  const auto result = reg::IcpRegistration{}.align(s.source, s.target, Eigen::Isometry3d::Identity(), prior);
  REQUIRE(result.ok());
  CHECK(result.prior_used);
  REQUIRE(result.degenerate());
  const Eigen::Isometry3d from_prior = prior.T_target_source.inverse() * result.T_target_source;
  CHECK(std::abs(from_prior.translation().x()) < 0.01);  // kept the prior's axial position
  requireClose(result.T_target_source, s.T_target_source, 0.07, 0.3);
}

// A vault (the arch of a cylinder of radius 2.5 m, axis x, from 20 to 160
// deg) sampled in rings across the axis, as a spinning LIDAR sees it;
// `phase` shifts the rings by half a step along and around the axis, as the
// next scan's rings fall between the last one's.
reg::PreparedCloud vaultRings(bool phase) {
  constexpr double kRadius = 2.5, kStep = 8.0 * M_PI / 180.0, kFirst = 20.0 * M_PI / 180.0;
  const double offset = phase ? 0.5 : 0.0;
  reg::PointCloud cloud;
  for (int ring = -30; ring <= 30; ++ring) {
    const auto x = static_cast<float>((ring + offset) * 0.1);
    for (double a = kFirst + offset * kStep; a < M_PI - kFirst; a += kStep)
      cloud.positions.emplace_back(x, static_cast<float>(kRadius * std::cos(a)),
                                   static_cast<float>(kRadius * std::sin(a)));
  }
  reg::NormalConfig normals;
  normals.viewpoint = {0.0f, 0.0f, 1.0f};
  return reg::PreparedCloud::build(cloud, normals);
}

TEST_CASE("on a curved vault the symmetric metric is unbiased where point-to-plane is pulled off the truth") {
  const auto source = vaultRings(true), target = vaultRings(false);
  // Same frame: the truth is the identity, and the guess too.
  reg::IcpConfig plane;
  reg::IcpConfig symmetric;
  symmetric.metric = reg::IcpMetric::Symmetric;
  const auto a = reg::IcpRegistration(plane).align(source, target, Eigen::Isometry3d::Identity());
  const auto b = reg::IcpRegistration(symmetric).align(source, target, Eigen::Isometry3d::Identity());
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  INFO("height: point-to-plane " << a.T_target_source.translation().z() << " m, symmetric "
                                 << b.T_target_source.translation().z() << " m");
  // Each arch point is ~6 mm inside the target's tangent plane, always
  // towards the axis: point-to-plane lifts the cloud by millimetres.
  CHECK(a.T_target_source.translation().z() > 0.003);
  // Height is where the curvature pulls. (Turning about the arch's own axis
  // is degenerate, so sideways and roll are left to the sampling's ends.)
  CHECK(std::abs(b.T_target_source.translation().z()) < 0.0005);
}

// A corridor's floor and walls (grids, 10 cm) and, in the source only, a
// cable: collinear points 0.3 m in front of the left wall. A normal fitted to
// a line is arbitrary; the symmetric metric measures along it.
reg::PreparedCloud corridorWithCable(bool cable) {
  reg::PointCloud cloud;
  for (double x = -10.0; x <= 10.0; x += 0.1) {
    for (double y = -2.0; y <= 2.0; y += 0.1) cloud.positions.emplace_back(x, y, 0.0f);
    for (double z = 0.1; z <= 3.0; z += 0.1) {
      cloud.positions.emplace_back(x, 2.0f, z);
      cloud.positions.emplace_back(x, -2.0f, z);
    }
  }
  if (cable)
    for (double x = -8.0; x <= 8.0; x += 0.02) cloud.positions.emplace_back(x, 1.7f, 1.5f + 0.02 * x);
  reg::NormalConfig normals;
  normals.viewpoint = {0.0f, 0.0f, 1.0f};
  return reg::PreparedCloud::build(cloud, normals);
}

TEST_CASE("the symmetric metric skips source points less planar than min_source_planarity") {
  const auto source = corridorWithCable(true), target = corridorWithCable(false);
  reg::IcpConfig config;
  config.metric = reg::IcpMetric::Symmetric;
  const auto pulled = reg::IcpRegistration(config).align(source, target, Eigen::Isometry3d::Identity());
  config.min_source_planarity = 0.5;
  const auto kept = reg::IcpRegistration(config).align(source, target, Eigen::Isometry3d::Identity());
  REQUIRE(pulled.ok());
  REQUIRE(kept.ok());
  const auto e_pulled = reg::poseError(pulled.T_target_source, Eigen::Isometry3d::Identity());
  const auto e_kept = reg::poseError(kept.T_target_source, Eigen::Isometry3d::Identity());
  INFO("without: " << e_pulled.translation_m << " m, " << e_pulled.rotation_deg << " deg, " << pulled.inliers
                   << " inliers; with: " << e_kept.translation_m << " m, " << e_kept.rotation_deg << " deg, "
                   << kept.inliers << " inliers");
  // The 801 cable points (and the grids' corner points) are below the
  // threshold; only they are dropped.
  const auto low = static_cast<std::size_t>(
      std::count_if(source.planarity().begin(), source.planarity().end(), [](float p) { return p < 0.5f; }));
  CHECK(low >= 801);
  CHECK(pulled.inliers - kept.inliers >= 801);
  CHECK(pulled.inliers - kept.inliers <= low);
  // Fitness counts the points that may match: the check is not a poor overlap.
  CHECK(kept.fitness == Approx(static_cast<double>(kept.inliers) / static_cast<double>(source.size() - low)));
  CHECK(kept.fitness > 0.99);
  CHECK(e_pulled.translation_m > 0.002);
  CHECK(e_kept.translation_m < 1e-4);
  CHECK(e_kept.rotation_deg < 1e-3);
}

TEST_CASE("fitness is the overlap: the target planarity check drops pairs, not overlap") {
  const auto cloud = corridorWithCable(true);
  reg::IcpConfig config;
  config.metric = reg::IcpMetric::Symmetric;
  config.min_target_planarity = 0.5;
  const auto r = reg::IcpRegistration(config).align(cloud, cloud, Eigen::Isometry3d::Identity());
  REQUIRE(r.ok());
  INFO(r.inliers << " inliers of " << cloud.size() << " points, fitness " << r.fitness);
  // The cable's points find their own (non-planar) targets: no residual, but overlap.
  CHECK(r.inliers + 801 <= cloud.size());
  CHECK(r.fitness > 0.999);
  // Moved half its length along itself, half the corridor overlaps (plus the
  // 0.5 m correspondence reach: 10.5 of 20 m).
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation().x() = 10.0;
  config.max_iterations = 1;
  const auto half = reg::IcpRegistration(config).align(cloud, cloud, far);
  CHECK(half.fitness > 0.5);
  CHECK(half.fitness < 0.6);
}

TEST_CASE("min_source_planarity does not change the point-to-plane metric") {
  const auto source = corridorWithCable(true), target = corridorWithCable(false);
  reg::IcpConfig config;
  const auto before = reg::IcpRegistration(config).align(source, target, Eigen::Isometry3d::Identity());
  config.min_source_planarity = 0.5;
  const auto after = reg::IcpRegistration(config).align(source, target, Eigen::Isometry3d::Identity());
  CHECK(before.inliers == after.inliers);
  CHECK(before.T_target_source.isApprox(after.T_target_source));
}

TEST_CASE("the symmetric metric recovers known transforms in a room and a featured corridor") {
  reg::IcpConfig config;
  config.metric = reg::IcpMetric::Symmetric;
  const Scene r = room(motion(0.4, -0.2, 6.0));
  const auto in_room = reg::IcpRegistration(config).align(r.source, r.target, Eigen::Isometry3d::Identity());
  REQUIRE(in_room.ok());
  requireClose(in_room.T_target_source, r.T_target_source, 0.02, 0.2);
  const Scene c = corridor(true, motion(0.6, 0.1, 3.0));
  const auto in_corridor = reg::IcpRegistration(config).align(c.source, c.target, Eigen::Isometry3d::Identity());
  REQUIRE(in_corridor.ok());
  requireClose(in_corridor.T_target_source, c.T_target_source, 0.03, 0.2);
  CHECK_FALSE(in_corridor.degenerate());
}

TEST_CASE("the result is identical for 1 and 4 threads") {
  const Scene s = room(motion(0.3, 0.2, 4.0));
  reg::IcpConfig one, four;
  four.threads = 4;
  const auto a = reg::IcpRegistration(one).align(s.source, s.target, Eigen::Isometry3d::Identity());
  const auto b = reg::IcpRegistration(four).align(s.source, s.target, Eigen::Isometry3d::Identity());
  CHECK(a.T_target_source.matrix() == b.T_target_source.matrix());
  CHECK(a.hessian == b.hessian);
  CHECK(a.iterations == b.iterations);
  CHECK(a.rmse_m == b.rmse_m);
}

TEST_CASE("an empty, tiny or far-away cloud gives a failed result with a reason") {
  const Scene s = room(Eigen::Isometry3d::Identity());
  const reg::IcpRegistration icp;
  const auto empty = reg::PreparedCloud::build(reg::PointCloud{}, reg::NormalConfig{});
  auto result = icp.align(empty, s.target, Eigen::Isometry3d::Identity());
  CHECK_FALSE(result.ok());
  CHECK_FALSE(result.converged);
  CHECK_THAT(result.failure, Catch::Matchers::Contains("source cloud has 0 points"));

  reg::PointCloud few;
  for (int i = 0; i < 5; ++i) few.positions.emplace_back(1.0f * i, 0.0f, 0.0f);
  result = icp.align(s.source, reg::PreparedCloud::build(few, reg::NormalConfig{}), Eigen::Isometry3d::Identity());
  CHECK_THAT(result.failure, Catch::Matchers::Contains("target cloud has 5 points"));

  result = icp.align(s.source, s.target, Eigen::Isometry3d(Eigen::Translation3d(100, 0, 0)));
  CHECK_THAT(result.failure, Catch::Matchers::Contains("correspondences"));
  CHECK_FALSE(result.converged);
}

TEST_CASE("the configured method is built by name") {
  reg::RegistrationConfig config;
  CHECK(reg::makeRegistration(config)->name() == "icp");
  config.method = "magic";
  CHECK_THROWS_WITH(reg::makeRegistration(config), Catch::Matchers::Contains("'magic' is unknown"));
}

TEST_CASE("the real KITTI pair registers from the identity within 3 cm and 0.5 deg of the reference") {
  const auto data = tslam::test::dataDir();
  if (!data) TSLAM_SKIP("shared data not found (TSLAM_DATA_DIR)");
  const auto dir = *data / "scans/kitti_pair";
  std::ifstream in(dir / "T_target_source.txt");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) in >> m(i / 4, i % 4);
  REQUIRE(in);
  const reg::RegistrationConfig config;
  const auto source =
      reg::PreparedCloud::build(reg::readCloud(dir / "source.ply").cloud, config.sampling, config.normals);
  const auto target =
      reg::PreparedCloud::build(reg::readCloud(dir / "target.ply").cloud, config.sampling, config.normals);
  const auto result = reg::makeRegistration(config)->align(source, target, Eigen::Isometry3d::Identity());
  REQUIRE(result.ok());
  CHECK(result.converged);
  requireClose(result.T_target_source, Eigen::Isometry3d(m), 0.03, 0.5);
  CHECK_FALSE(result.degenerate());
}

namespace {

// What a camera with a 60 deg horizontal field of view sees of the room:
// the room scan cropped to +-30 deg about the sensor's x axis.
reg::PointCloud cameraView(const Eigen::Isometry3d& T_world_sensor, std::uint64_t seed) {
  reg::synthetic::ScanConfig config;
  config.spacing_m = 0.05;
  config.noise_m = 0.003;
  config.seed = seed;
  const reg::PointCloud all = reg::synthetic::roomScan({5, 5, 2.5}, T_world_sensor, config);
  const float half_view = std::tan(static_cast<float>(M_PI) / 6.0f);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Eigen::Vector3f& p = all.positions[i];
    if (p.x() > 0.0f && std::abs(p.y()) < half_view * p.x()) kept.push_back(i);
  }
  return all.select(kept);
}

}  // namespace

// The target looks into a corner of the room; the source has turned 20 deg
// further. Source points of one wall beyond the target's view find their
// nearest target points on the other wall round the corner, within the
// correspondence reach, and pull the match along that wall.
TEST_CASE("with partial overlap at a corner, the normal-angle check drops the pairs across it") {
  reg::SamplingConfig sampling;
  sampling.voxel_m = 0.15;
  const Eigen::Isometry3d T_target_source(Eigen::Translation3d(0.05, 0.02, 0.0) *
                                          Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  double worst_unchecked_m = 0.0, worst_checked_m = 0.0;
  for (const double heading_deg : {35.0, 40.0, 45.0, 50.0, 55.0})
    for (const std::uint64_t seed : {1, 3, 5}) {
      const Eigen::Isometry3d T_world_target(Eigen::Translation3d(-0.8, 0.5, 0.55) *
                                             Eigen::AngleAxisd(heading_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
      const auto target = reg::PreparedCloud::build(cameraView(T_world_target, seed), sampling, {});
      const auto source =
          reg::PreparedCloud::build(cameraView(T_world_target * T_target_source, seed + 1), sampling, {});
      const auto error_m = [&](double max_normal_angle_deg) {
        reg::IcpConfig config;
        config.metric = reg::IcpMetric::Symmetric;
        config.max_correspondence_distance_m = 0.5;
        config.max_normal_angle_deg = max_normal_angle_deg;
        const auto r = reg::IcpRegistration(config).align(source, target, Eigen::Isometry3d::Identity());
        REQUIRE(r.ok());
        return reg::poseError(r.T_target_source, T_target_source).translation_m;
      };
      worst_unchecked_m = std::max(worst_unchecked_m, error_m(180.0));
      worst_checked_m = std::max(worst_checked_m, error_m(30.0));
    }
  INFO("worst translation error: no check " << worst_unchecked_m << " m, 30 deg check " << worst_checked_m << " m");
  // Measured: 0.433 m (at a 40 deg heading) against 0.028 m.
  CHECK(worst_unchecked_m > 0.2);
  CHECK(worst_checked_m < 0.04);
}
