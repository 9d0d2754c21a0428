// Descriptor-based registration: ISS key points, FPFH invariance, descriptor
// matching, and the whole method from arbitrary rotations on synthetic and
// real clouds; "no reliable match" on unrelated or ambiguous clouds; seed
// determinism; bad input.
#include <catch2/catch.hpp>
#include <fstream>
#include <limits>
#include <random>

#include "test_support.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/feature_registration.hpp"
#include "tslam/registration/registration_config.hpp"
#include "tslam/registration/se3.hpp"
#include "tslam/registration/synthetic.hpp"

namespace reg = tslam::registration;

namespace {

reg::SamplingConfig sampling() {
  reg::SamplingConfig s;
  s.voxel_m = 0.25;
  return s;
}

// A pose far outside ICP's basin: yaw anywhere, metres away.
Eigen::Isometry3d farPose(double x, double y, double yaw_deg) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, 0.1) *
                           Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
}

// `cloud` (sensor at its origin) expressed in a frame s' with p = P * p',
// prepared with the sensor as viewpoint: a scan of the same scene taken
// with the sensor at P^-1 in the original frame's terms.
reg::PreparedCloud movedScan(const reg::PointCloud& cloud, const Eigen::Isometry3d& P) {
  reg::NormalConfig normals;
  normals.viewpoint = (P.inverse() * Eigen::Vector3d::Zero()).cast<float>();
  return reg::PreparedCloud::build(cloud.transformed(P.inverse()), sampling(), normals);
}

reg::PointCloud roomCloud(const Eigen::Isometry3d& T_world_sensor, std::uint64_t seed) {
  reg::synthetic::ScanConfig config;
  config.spacing_m = 0.1;
  config.seed = seed;
  return reg::synthetic::roomScan({10, 7, 3}, T_world_sensor, config);
}

// A yard: a 24 m x 24 m floor with 16 boxes of random size and heading
// (the layout is fixed; `noise_seed` draws the measurement noise), all of it
// seen, in the yard's frame. `point_symmetric`: each box has a twin turned
// 180 deg about the yard's centre, so the yard looks the same both ways.
reg::PointCloud yardCloud(std::uint64_t noise_seed, bool point_symmetric = false) {
  std::mt19937_64 layout(11), measurement(noise_seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  reg::PointCloud cloud;
  auto add = [&](const Eigen::Vector3d& p) {
    cloud.positions.push_back(
        (p + Eigen::Vector3d(noise(measurement), noise(measurement), noise(measurement))).cast<float>());
  };
  for (double x = -12.0; x <= 12.0; x += 0.1)
    for (double y = -12.0; y <= 12.0; y += 0.1) add({x, y, 0.0});
  for (int b = 0; b < 16; ++b) {
    const Eigen::Vector3d half(0.25 + 0.75 * u(layout), 0.25 + 0.75 * u(layout), 0.25 + 0.75 * u(layout));
    const Eigen::Isometry3d T_yard_box(Eigen::Translation3d(-10 + 20 * u(layout), -10 + 20 * u(layout), half.z()) *
                                       Eigen::AngleAxisd(2 * M_PI * u(layout), Eigen::Vector3d::UnitZ()));
    const Eigen::Isometry3d T_yard_twin = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()) * T_yard_box;
    // Five faces (not the bottom) on a 0.1 m grid, in box coordinates.
    for (int axis = 0; axis < 3; ++axis) {
      const int i = (axis + 1) % 3, j = (axis + 2) % 3;
      for (double sign : {-1.0, 1.0}) {
        if (axis == 2 && sign < 0) continue;
        for (double a = -half[i]; a <= half[i]; a += 0.1)
          for (double c = -half[j]; c <= half[j]; c += 0.1) {
            Eigen::Vector3d p;
            p[axis] = sign * half[axis], p[i] = a, p[j] = c;
            add(T_yard_box * p);
            if (point_symmetric) add(T_yard_twin * p);
          }
      }
    }
  }
  return cloud;
}

void requireClose(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth, double t_m, double r_deg) {
  const auto e = reg::poseError(estimate, truth);
  INFO("error " << e.translation_m << " m, " << e.rotation_deg << " deg");
  REQUIRE(e.translation_m < t_m);
  REQUIRE(e.rotation_deg < r_deg);
}

struct KittiPair {
  reg::PointCloud source, target;
  Eigen::Isometry3d T_target_source;
};

std::optional<KittiPair> kittiPair() {
  const auto data = tslam::test::dataDir();
  if (!data) return std::nullopt;
  const auto dir = *data / "scans/kitti_pair";
  std::ifstream in(dir / "T_target_source.txt");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) in >> m(i / 4, i % 4);
  if (!in) return std::nullopt;
  return KittiPair{reg::readCloud(dir / "source.ply").cloud, reg::readCloud(dir / "target.ply").cloud,
                   Eigen::Isometry3d(m)};
}

// A flat 10 m x 10 m floor (0.1 m grid, 5 mm noise), optionally with a
// 0.8 m cube standing on it at (2, 1).
reg::PointCloud floorWithCube(bool with_cube) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  reg::PointCloud cloud;
  for (float x = -5.0f; x <= 5.0f; x += 0.1f)
    for (float y = -5.0f; y <= 5.0f; y += 0.1f) cloud.positions.emplace_back(x, y, noise(rng));
  if (with_cube) {
    const Eigen::Vector3f corner(1.6f, 0.6f, 0.0f);
    for (float a = 0.0f; a <= 0.8f; a += 0.05f)
      for (float b = 0.0f; b <= 0.8f; b += 0.05f) {
        for (const Eigen::Vector3f& p :
             {Eigen::Vector3f(a, b, 0.8f), Eigen::Vector3f(0, a, b), Eigen::Vector3f(0.8f, a, b),
              Eigen::Vector3f(a, 0, b), Eigen::Vector3f(a, 0.8f, b)})
          cloud.positions.push_back(corner + p + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
      }
  }
  return cloud;
}

reg::PreparedCloud prepareWithViewpointAbove(reg::PointCloud cloud) {
  reg::NormalConfig normals;
  normals.viewpoint = {0.0f, 0.0f, 10.0f};
  return reg::PreparedCloud::build(std::move(cloud), normals);
}

}  // namespace

TEST_CASE("ISS finds no key point on a plane, and key points only on and around a cube standing on it") {
  reg::IssConfig config;
  CHECK(reg::detectIssKeypoints(prepareWithViewpointAbove(floorWithCube(false)), config).empty());
  const auto cloud = prepareWithViewpointAbove(floorWithCube(true));
  const auto keypoints = reg::detectIssKeypoints(cloud, config);
  REQUIRE_FALSE(keypoints.empty());
  const Eigen::Vector3f cube_centre(2.0f, 1.0f, 0.4f);
  for (std::size_t i : keypoints) CHECK((cloud.positions()[i] - cube_centre).norm() < 0.6f + 0.8f);
  // Non-maximum suppression: no two key points closer than its radius.
  for (std::size_t a = 0; a < keypoints.size(); ++a)
    for (std::size_t b = a + 1; b < keypoints.size(); ++b)
      CHECK((cloud.positions()[keypoints[a]] - cloud.positions()[keypoints[b]]).norm() > config.non_max_radius_m);
  config.max_keypoints = 1;
  CHECK(reg::detectIssKeypoints(cloud, config).size() == 1);
  config.salient_radius_m = 0.0;
  CHECK_THROWS_AS(reg::detectIssKeypoints(cloud, config), std::invalid_argument);
}

TEST_CASE("FPFH descriptors do not change when the cloud is rotated and moved") {
  const reg::PointCloud raw = roomCloud(farPose(1.0, 0.5, 0.0) * Eigen::Translation3d(0, 0, 1.2), 1);
  const auto original = reg::PreparedCloud::build(raw, sampling(), {});
  const Eigen::Isometry3d P = farPose(4.0, -7.0, 133.0);
  reg::NormalConfig normals;
  normals.viewpoint = (P * Eigen::Vector3d::Zero()).cast<float>();
  // Same points (already sampled), in another frame.
  const auto moved = reg::PreparedCloud::build(original.cloud().transformed(P), normals);
  std::vector<std::size_t> indices;
  for (std::size_t i = 0; i < original.size(); i += 37) indices.push_back(i);
  const reg::FpfhConfig config;
  const auto a = reg::computeFpfh(original, indices, config);
  const auto b = reg::computeFpfh(moved, indices, config);
  REQUIRE(a.indices.size() > indices.size() / 2);
  REQUIRE(a.indices == b.indices);
  for (std::size_t k = 0; k < a.descriptors.size(); ++k) {
    CHECK(a.descriptors[k].segment<11>(0).sum() == Approx(100.0f));
    // A neighbour at exactly the radius, or a pair on a bin edge, may move
    // with float rounding; the histograms sum to 300.
    CHECK((a.descriptors[k] - b.descriptors[k]).lpNorm<1>() < 6.0f);
  }
  // Different places have different descriptors.
  CHECK((a.descriptors.front() - a.descriptors.back()).lpNorm<1>() > 6.0f);
}

TEST_CASE("FPFH and its persistence filter reject bad settings and keep a subset") {
  const auto cloud =
      reg::PreparedCloud::build(roomCloud(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.2)), 1), sampling(), {});
  reg::FpfhConfig config;
  CHECK_THROWS_AS(reg::computeFpfh(cloud, {cloud.size()}, config), std::invalid_argument);
  std::vector<std::size_t> all(cloud.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  reg::PersistenceConfig persistence;
  persistence.enabled = true;
  const auto persistent = reg::computePersistentFpfh(cloud, all, config, persistence);
  const auto plain = reg::computeFpfh(cloud, all, config);
  CHECK(persistent.indices.size() > 0);
  CHECK(persistent.indices.size() < plain.indices.size());
  persistence.scales = {0.5, 0.8};
  CHECK_THROWS_WITH(reg::computePersistentFpfh(cloud, all, config, persistence),
                    Catch::Matchers::Contains("contain 1"));
  persistence.scales = {1.0};
  CHECK_THROWS_AS(reg::computePersistentFpfh(cloud, all, config, persistence), std::invalid_argument);
  config.radius_m = -1.0;
  CHECK_THROWS_AS(reg::computeFpfh(cloud, all, config), std::invalid_argument);
}

TEST_CASE("the descriptor tree finds the brute-force nearest neighbour, mutual matching recovers a permutation") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 10.0f);
  std::vector<reg::FpfhDescriptor> target(300);
  for (auto& d : target)
    for (int k = 0; k < reg::kFpfhSize; ++k) d[k] = u(rng);
  const reg::DescriptorTree tree(target);
  for (int q = 0; q < 20; ++q) {
    reg::FpfhDescriptor query;
    for (int k = 0; k < reg::kFpfhSize; ++k) query[k] = u(rng);
    std::size_t best = 0;
    for (std::size_t i = 1; i < target.size(); ++i)
      if ((target[i] - query).squaredNorm() < (target[best] - query).squaredNorm()) best = i;
    std::size_t found = 0;
    float squared = 0.0f;
    REQUIRE(tree.nearest(query, found, squared));
    CHECK(found == best);
    CHECK(squared == Approx((target[best] - query).squaredNorm()));
  }
  // The source: the target reversed, slightly perturbed, plus 50 far outliers
  // that all share one nearest target (so they are not mutual).
  std::vector<reg::FpfhDescriptor> source(target.rbegin(), target.rend());
  for (auto& d : source) d.array() += 0.01f;
  for (int k = 0; k < 50; ++k) source.push_back(reg::FpfhDescriptor::Constant(1000.0f + static_cast<float>(k)));
  const auto mutual = reg::matchDescriptors(source, target, true);
  REQUIRE(mutual.size() == target.size());
  for (const auto& m : mutual) CHECK(m.target == target.size() - 1 - m.source);
  CHECK(reg::matchDescriptors(source, target, false).size() == source.size());
  CHECK(reg::matchDescriptors({}, target, true).empty());
}

TEST_CASE("feature registration recovers arbitrary rotations and large offsets in a synthetic yard") {
  // Target: the yard seen from 1.5 m above its centre; source: from a
  // sensor at P^-1, 10 m and any heading away.
  const Eigen::Isometry3d T_yard_target(Eigen::Translation3d(0.0, 0.0, 1.5));
  const auto target = reg::PreparedCloud::build(yardCloud(1).transformed(T_yard_target.inverse()), sampling(), {});
  const reg::PointCloud source_in_target = yardCloud(2).transformed(T_yard_target.inverse());
  const reg::FeatureRegistration method;
  const reg::IcpRegistration icp;
  for (double yaw : {75.0, 160.0, 250.0, 330.0}) {
    const Eigen::Isometry3d P = farPose(8.0 * std::cos(yaw), 6.0 * std::sin(yaw), yaw);
    INFO("yaw " << yaw);
    const auto source = movedScan(source_in_target, P);
    // ICP from the identity guess is far outside its basin here...
    const auto icp_result = icp.align(source, target, Eigen::Isometry3d::Identity());
    CHECK((!icp_result.ok() || reg::poseError(icp_result.T_target_source, P).translation_m > 0.5));
    // ...the feature method ignores the guess.
    const auto result = method.align(source, target, Eigen::Isometry3d::Identity());
    INFO(result.failure);
    REQUIRE(result.ok());
    requireClose(result.T_target_source, P, 0.05, 0.5);
    CHECK(result.fitness > 0.8);
  }
}

TEST_CASE("an ambiguous coarse match is settled by the dense refinement, or refused when that ties too") {
  const Eigen::Isometry3d T_yard_target(Eigen::Translation3d(0.0, 0.0, 1.5));
  const auto target = reg::PreparedCloud::build(yardCloud(1).transformed(T_yard_target.inverse()), sampling(), {});
  const Eigen::Isometry3d P = farPose(-6.0, 5.0, 130.0);
  const auto source = movedScan(yardCloud(2).transformed(T_yard_target.inverse()), P);
  reg::FeatureConfig config;
  config.min_confidence = 1.01;  // every coarse match is "ambiguous"
  const auto settle = [&](const reg::PreparedCloud& from, const reg::PreparedCloud& to) {
    return reg::FeatureRegistration(config).alignFeatures(from, reg::computeFeatures(from, config), to,
                                                          reg::computeFeatures(to, config));
  };
  const auto settled = settle(source, target);
  REQUIRE(settled.coarse.ambiguous);
  INFO(settled.refined.failure);
  REQUIRE(settled.refined.ok());
  CHECK(settled.settled_by_refinement);
  CHECK_FALSE(settled.runner_up_chosen);
  requireClose(settled.refined.T_target_source, P, 0.05, 0.5);
  // A yard that looks the same turned 180 deg: the two poses are distinct
  // basins that fit alike. (Forcing a tie on the plain yard by the margin
  // alone depended on whether the runner-up's refinement slid into the
  // best's basin, which x86-64 and aarch64 arithmetic decided differently.)
  const auto symmetric_target =
      reg::PreparedCloud::build(yardCloud(1, true).transformed(T_yard_target.inverse()), sampling(), {});
  const auto symmetric_source = movedScan(yardCloud(2, true).transformed(T_yard_target.inverse()), P);
  const auto refused = settle(symmetric_source, symmetric_target);
  INFO(refused.refined.failure);
  REQUIRE(refused.coarse.ambiguous);
  CHECK_FALSE(refused.refined.ok());
  CHECK_FALSE(refused.settled_by_refinement);
  CHECK_THAT(refused.refined.failure, Catch::Matchers::StartsWith("no reliable match: ambiguous"));
  CHECK_THAT(refused.refined.failure, Catch::Matchers::Contains("refined fitness"));
}

TEST_CASE("a box room is too symmetric: no reliable match rather than a flipped one") {
  const Eigen::Isometry3d T_world_target(Eigen::Translation3d(0.0, 0.0, 1.2));
  const auto target = reg::PreparedCloud::build(roomCloud(T_world_target, 1), sampling(), {});
  const auto source = reg::PreparedCloud::build(roomCloud(T_world_target * farPose(1.0, 0.5, 75.0), 2), sampling(), {});
  const auto result = reg::FeatureRegistration{}.align(source, target, Eigen::Isometry3d::Identity());
  CHECK_THAT(result.failure, Catch::Matchers::StartsWith("no reliable match"));
}

TEST_CASE("the real KITTI pair is registered from arbitrary rotations as well as ICP does from the identity") {
  const auto pair = kittiPair();
  if (!pair) TSLAM_SKIP("KITTI pair not found (set TSLAM_DATA_DIR)");
  const auto target = reg::PreparedCloud::build(pair->target, sampling(), {});
  const reg::FeatureConfig config;
  const reg::FeatureRegistration method(config);
  const auto target_features = reg::computeFeatures(target, config);
  const reg::IcpRegistration icp;
  for (const auto& P : {farPose(7.0, -3.0, 200.0), farPose(-2.0, 9.0, 95.0), farPose(0.0, 0.0, 310.0)}) {
    const auto source = movedScan(pair->source, P);
    const Eigen::Isometry3d T_truth = pair->T_target_source * P;
    const auto from_identity = icp.align(source, target, P);  // the identity guess, in the moved frame
    REQUIRE(from_identity.ok());
    const auto icp_error = reg::poseError(from_identity.T_target_source, T_truth);
    const auto alignment = method.alignFeatures(source, reg::computeFeatures(source, config), target, target_features);
    INFO(alignment.refined.failure);
    REQUIRE(alignment.coarse.reliable);
    REQUIRE(alignment.refined.ok());
    CHECK(alignment.coarse.inliers >= static_cast<std::size_t>(config.min_inliers));
    CHECK(alignment.coarse.confidence > config.min_confidence);
    requireClose(alignment.coarse.T_target_source, T_truth, 1.0, 5.0);
    const auto e = reg::poseError(alignment.refined.T_target_source, T_truth);
    CHECK(e.translation_m < icp_error.translation_m + 0.02);
    CHECK(e.rotation_deg < icp_error.rotation_deg + 0.2);
  }
}

TEST_CASE("unrelated clouds give no reliable match, not a wrong one") {
  const auto room =
      reg::PreparedCloud::build(roomCloud(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.2)), 1), sampling(), {});
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.1;
  const auto corridor = reg::PreparedCloud::build(
      reg::synthetic::corridorScan(40, 4, 3, true, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.2)), scan),
      sampling(), {});
  const reg::FeatureRegistration method;
  const auto result = method.align(room, corridor, Eigen::Isometry3d::Identity());
  CHECK_FALSE(result.ok());
  CHECK_THAT(result.failure, Catch::Matchers::StartsWith("no reliable match"));
  CHECK(result.T_target_source.isApprox(Eigen::Isometry3d::Identity()));  // the guess, untouched
  if (const auto pair = kittiPair()) {
    const auto kitti = reg::PreparedCloud::build(pair->source, sampling(), {});
    CHECK_FALSE(method.align(kitti, room, Eigen::Isometry3d::Identity()).ok());
    CHECK_FALSE(method.align(corridor, kitti, Eigen::Isometry3d::Identity()).ok());
  }
}

TEST_CASE("a featureless corridor gives no reliable match: its axis is ambiguous") {
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.1;
  scan.noise_m = 0.01;
  const auto at = [&](double x, std::uint64_t seed) {
    scan.seed = seed;
    return reg::PreparedCloud::build(
        reg::synthetic::corridorScan(60, 4, 3, false, Eigen::Isometry3d(Eigen::Translation3d(x, 0, 1.2)), scan),
        sampling(), {});
  };
  const auto result = reg::FeatureRegistration{}.align(at(2.0, 2), at(0.0, 1), Eigen::Isometry3d::Identity());
  CHECK_FALSE(result.ok());
  CHECK_THAT(result.failure, Catch::Matchers::StartsWith("no reliable match"));
}

TEST_CASE("the same seed gives the same result, the estimate does not depend on the seed") {
  const auto target = reg::PreparedCloud::build(yardCloud(1), sampling(), {});
  const Eigen::Isometry3d P = farPose(3.0, -2.0, 140.0);
  const auto source = movedScan(yardCloud(2), P);
  reg::FeatureConfig config;
  const auto source_features = reg::computeFeatures(source, config);
  const auto target_features = reg::computeFeatures(target, config);
  const auto first = reg::matchFeatures(source_features, target_features, config);
  const auto again = reg::matchFeatures(source_features, target_features, config);
  REQUIRE(first.reliable);
  requireClose(first.T_target_source, P, 0.3, 5.0);
  CHECK(first.T_target_source.matrix() == again.T_target_source.matrix());
  CHECK(first.inliers == again.inliers);
  CHECK(first.runner_up_inliers == again.runner_up_inliers);
  config.ransac.seed = 99;
  const auto other = reg::matchFeatures(source_features, target_features, config);
  REQUIRE(other.reliable);
  // Another seed draws other hypotheses: the coarse estimate lands as close
  // to the truth (inside the dense refinement's basin), not on the same bits;
  // which inliers a seed finds also differs between x86-64 and aarch64's
  // fused multiply-adds.
  requireClose(other.T_target_source, P, 0.3, 5.0);
  // Threads change nothing either.
  config.iss.threads = config.fpfh.threads = 3;
  const auto threaded = reg::computeFeatures(source, config);
  CHECK(threaded.positions == source_features.positions);
  CHECK(threaded.descriptors == source_features.descriptors);
}

TEST_CASE("empty or non-finite clouds give a failed result naming the problem") {
  const reg::FeatureRegistration method;
  const auto room =
      reg::PreparedCloud::build(roomCloud(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.2)), 1), sampling(), {});
  const auto empty = reg::PreparedCloud::build(reg::PointCloud{}, reg::NormalConfig{});
  auto result = method.align(empty, room, Eigen::Isometry3d::Identity());
  CHECK_THAT(result.failure, Catch::Matchers::Contains("source cloud has 0 points"));
  result = method.align(room, empty, Eigen::Isometry3d::Identity());
  CHECK_THAT(result.failure, Catch::Matchers::Contains("target cloud has 0 points"));
  CHECK(reg::computeFeatures(empty, {}).positions.empty());

  reg::PointCloud with_nan = room.cloud();
  with_nan.normals.clear();
  with_nan.positions[7].x() = std::numeric_limits<float>::quiet_NaN();
  const auto bad = reg::PreparedCloud::build(std::move(with_nan), reg::NormalConfig{});
  result = method.align(room, bad, Eigen::Isometry3d::Identity());
  CHECK_FALSE(result.ok());
  CHECK_THAT(result.failure, Catch::Matchers::Contains("target cloud") && Catch::Matchers::Contains("point 7") &&
                                 Catch::Matchers::Contains("non-finite"));
  CHECK_THROWS_AS(reg::computeFeatures(bad, {}), std::invalid_argument);
}

TEST_CASE("the feature method is built by name from the registration config") {
  reg::RegistrationConfig config;
  config.method = "feature";
  config.features.ransac.seed = 7;
  const auto method = reg::makeRegistration(config);
  REQUIRE(method->name() == "feature");
  const auto* feature = dynamic_cast<const reg::FeatureRegistration*>(method.get());
  REQUIRE(feature != nullptr);
  CHECK(feature->config().ransac.seed == 7);
}
