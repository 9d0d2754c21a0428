// Loop closure beyond the neighbours' reach: on synthetic corridor scans, a
// return whose estimate is metres off closes from the place hypothesis, and a
// false candidate (another scene, or a match the graph's uncertainty cannot
// explain) is refused.
#include <catch2/catch.hpp>
#include <map>

#include "tslam/app/config.hpp"
#include "tslam/app/loop_closure.hpp"
#include "tslam/registration/synthetic.hpp"

using namespace tslam::app;
namespace reg = tslam::registration;

namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Isometry3d poseAt(double x_m, double y_m, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x_m, y_m, 1.0);
  T.linear() = Eigen::AngleAxisd(yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// A scan of an 80 m corridor with door frames and wall boxes (x observable),
// prepared as the pipeline prepares keyframe clouds.
std::shared_ptr<const reg::PreparedCloud> corridorCloud(const Eigen::Isometry3d& T_world_sensor, std::uint64_t seed) {
  const reg::RegistrationConfig config = surveyRegistrationDefaults();
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.1;
  scan.range_m = 20.0;
  scan.seed = seed;
  const auto cloud = reg::synthetic::corridorScan(80.0, 4.0, 3.0, true, T_world_sensor, scan);
  return std::make_shared<const reg::PreparedCloud>(reg::PreparedCloud::build(cloud, config.sampling, config.normals));
}

// Keyframes of the first pass along the corridor, 1 m apart, at their true poses.
struct FirstPass {
  std::vector<LoopCandidate> keyframes;
  std::map<tslam::graph::VertexId, std::shared_ptr<const reg::PreparedCloud>> clouds;
  CloudLookup lookup() const {
    return [this](tslam::graph::VertexId id) { return clouds.at(id); };
  }
};

FirstPass firstPass() {
  FirstPass pass;
  for (int i = 0; i <= 12; ++i) {
    const Eigen::Isometry3d T = poseAt(-4.0 + i, 0.0, 0.0);
    pass.keyframes.push_back({i, T, 0.0});
    pass.clouds[i] = corridorCloud(T, 100 + static_cast<std::uint64_t>(i));
  }
  return pass;
}

Eigen::Matrix3d diagonalCovariance(double sigma_x_m, double sigma_y_m, double sigma_z_m) {
  return Eigen::Vector3d(sigma_x_m * sigma_x_m, sigma_y_m * sigma_y_m, sigma_z_m * sigma_z_m).asDiagonal();
}

}  // namespace

TEST_CASE("a return 3 m off laterally and 2 deg off in heading closes from the place hypothesis") {
  const LoopClosureConfig config;
  reg::RegistrationConfig registration = surveyRegistrationDefaults();
  FirstPass pass = firstPass();
  const Eigen::Isometry3d T_world_true = poseAt(2.3, 0.15, 1.0);
  const auto cloud = corridorCloud(T_world_true, 7);
  // The drifted graph: 0.6 m ahead, 3 m to the side, 2 deg turned; its
  // uncertainty says so (lateral sigma 2 m, along 0.5 m).
  const Eigen::Isometry3d T_world_estimate = poseAt(2.9, 3.15, 3.0);
  const Eigen::Matrix3d covariance = diagonalCovariance(0.5, 2.0, 0.1);
  REQUIRE(beyondNeighbourReach(covariance, registration.icp.max_correspondence_distance_m, config));

  const auto candidates = gateCandidates(T_world_estimate, covariance, pass.keyframes, config);
  REQUIRE_FALSE(candidates.empty());
  CHECK(candidates.size() <= static_cast<std::size_t>(config.max_candidates));
  for (std::size_t i = 1; i < candidates.size(); ++i)
    CHECK(candidates[i - 1].gate_distance_sq <= candidates[i].gate_distance_sq);

  const auto close = [&](LoopClosureStats& stats) {
    const auto fine = reg::makeRegistration(registration);
    LoopClosureSearch search(config, registration.icp, *fine);
    auto closure = search.search(T_world_estimate, covariance, *cloud, candidates, pass.lookup());
    stats = search.stats();
    return closure;
  };
  LoopClosureStats stats;

  SECTION("survey ICP: the corridor's axis is degenerate, the hypothesis holds it, the rest is exact") {
    const auto closure = close(stats);
    REQUIRE(closure);
    INFO("target " << closure->target << ", fitness " << closure->result.fitness);
    const Eigen::Vector3d d = closure->T_world_implied.translation() - T_world_true.translation();
    CHECK(d.tail<2>().norm() < 0.05);  // across and vertical
    CHECK(Eigen::AngleAxisd(closure->T_world_implied.linear().transpose() * T_world_true.linear()).angle() <
          0.2 * kDegToRad);
    CHECK(std::abs(d.x()) < 1.0);  // the keyframe spacing: the edge has no information along x
    REQUIRE(closure->result.degenerate());
    CHECK(std::abs(closure->result.degenerate_directions.front()(0)) > 0.9);
    CHECK(stats.accepted == 1);
    CHECK(stats.candidates == candidates.size());
  }
  SECTION("with the axis counted as constrained, hypotheses that settle at different places are ambiguous") {
    // A scene that repeats (the magnets every 6.26 m): keyframe 8 (x = 4 m)
    // saw what keyframe 6 saw 2 m back, so its hypothesis settles 2 m ahead
    // of the others', fitting alike. (Without the repeat, whether a
    // hypothesis slides to another place on the boxes' end faces depended
    // on the last bits of the arithmetic: x86-64 and aarch64 differed.)
    pass.clouds[8] = corridorCloud(poseAt(2.0, 0.0, 0.0), 108);
    registration.icp.degeneracy_threshold = 1e-4;
    const auto closure = close(stats);
    CHECK_FALSE(closure);
    CHECK(stats.rejected_ambiguous == 1);
    CHECK(stats.accepted == 0);
  }
}

TEST_CASE("a candidate of another scene, or a match outside the graph's uncertainty, is refused") {
  const LoopClosureConfig config;
  const reg::RegistrationConfig registration = surveyRegistrationDefaults();
  const auto fine = reg::makeRegistration(registration);
  const FirstPass pass = firstPass();
  const Eigen::Isometry3d T_world_true = poseAt(2.3, 0.15, 1.0);
  const auto cloud = corridorCloud(T_world_true, 7);
  LoopClosureSearch search(config, registration.icp, *fine);

  SECTION("a keyframe of a room, where the graph says the corridor is, fits poorly") {
    reg::synthetic::ScanConfig scan;
    scan.seed = 3;
    const auto room = std::make_shared<const reg::PreparedCloud>(
        reg::PreparedCloud::build(reg::synthetic::roomScan({5.0, 5.0, 2.5}, poseAt(0.0, 0.0, 0.0), scan),
                                  registration.sampling, registration.normals));
    const std::vector<LoopCandidate> candidates{{99, poseAt(2.0, 0.0, 0.0), 0.0}};
    const auto closure = search.search(poseAt(2.9, 3.15, 3.0), diagonalCovariance(0.5, 2.0, 0.1), *cloud, candidates,
                                       [&](tslam::graph::VertexId) { return room; });
    CHECK_FALSE(closure);
    CHECK(search.stats().rejected_fitness == 1);
  }
  SECTION("a keyframe 3.7 m from the robot's place is not taken for it") {
    const std::vector<LoopCandidate> elsewhere{pass.keyframes.at(10)};  // x = 6 m
    const auto closure =
        search.search(T_world_true, diagonalCovariance(0.5, 0.5, 0.1), *cloud, elsewhere, pass.lookup());
    CHECK_FALSE(closure);
    CHECK(search.stats().accepted == 0);
    CHECK(search.stats().rejected_fitness + search.stats().rejected_off_place + search.stats().rejected_gate == 1);
  }
  SECTION("a true match 2 m to the side of an estimate the graph is sure of is outside the gate") {
    const Eigen::Isometry3d T_world_estimate = poseAt(2.3, 2.15, 1.0);
    const Eigen::Matrix3d confident = diagonalCovariance(0.05, 0.05, 0.05);
    CHECK_FALSE(beyondNeighbourReach(confident, registration.icp.max_correspondence_distance_m, config));
    // The gate leaves no candidate...
    CHECK(gateCandidates(T_world_estimate, confident, pass.keyframes, config).empty());
    // ...and a candidate forced on the search fits, but is refused by it.
    const std::vector<LoopCandidate> forced{pass.keyframes.at(6)};
    const auto closure = search.search(T_world_estimate, confident, *cloud, forced, pass.lookup());
    CHECK_FALSE(closure);
    CHECK(search.stats().rejected_gate == 1);
    CHECK(search.stats().accepted == 0);
  }
}

TEST_CASE("the gate's covariance is the scaled marginal plus the drift since the anchor, its sigmas floored") {
  LoopClosureConfig config;
  config.covariance_scale = 4.0;
  config.sigma_floor_m = 0.3;
  config.drift_along_per_m = 0.005;
  config.drift_heading_deg_per_m = 0.006;
  const Eigen::Matrix3d marginal = diagonalCovariance(1.0, 0.01, 0.01);
  // Heading along world y, 100 m since the anchor: along (world y) and
  // vertical 0.5 m; across (world x) 0.006 deg/m * 100 m carried over 100 m / 2: 0.524 m.
  const Eigen::Matrix3d gate = gateCovariance(marginal, poseAt(0.0, 0.0, 90.0), 100.0, config);
  const double across_m = 0.006 * kDegToRad * 100.0 * 100.0 / 2;
  CHECK(gate(0, 0) == Approx(4.0 + across_m * across_m));
  CHECK(gate(1, 1) == Approx(4e-4 + 0.25));
  CHECK(gate(2, 2) == Approx(4e-4 + 0.25));
  CHECK(std::abs(gate(0, 1)) < 1e-9);
  // At the anchor only the marginal: (2 m)^2 / (4 * 1 m^2) = 1 along x; along y the floor: (0.6 / 0.3)^2 = 4.
  const Eigen::Matrix3d at_anchor = gateCovariance(marginal, poseAt(0.0, 0.0, 90.0), 0.0, config);
  CHECK(positionGateDistanceSq({2.0, 0.0, 0.0}, at_anchor, config) == Approx(1.0));
  CHECK(positionGateDistanceSq({0.0, 0.6, 0.0}, at_anchor, config) == Approx(4.0));
  // Reach: sqrt(11.34 * 4) = 6.7 m along x, beyond a 0.5 m basin; 2 cm sigmas are within it (no floor here).
  CHECK(beyondNeighbourReach(at_anchor, 0.5, config));
  CHECK_FALSE(beyondNeighbourReach(diagonalCovariance(0.02, 0.02, 0.02), 0.5, config));
}
