// The pipeline's feature fallback: when a guess is poor, the gate that keeps
// a feature match only where it agrees with the guess's uncertainty (an
// aliased one, a tunnel period off, is rejected), on constructed results,
// the real KITTI pair, and a short simulated survey with every guess poor.
#include <catch2/catch.hpp>
#include <fstream>

#include "test_support.hpp"
#include "tslam/app/feature_fallback.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/registration/cloud_io.hpp"
#include "tslam/registration/se3.hpp"
#include "tslam/registration/synthetic.hpp"

using namespace tslam::app;
namespace reg = tslam::registration;

namespace {

constexpr double kPeriodM = 32.0;  // the simulated ring's magnet lattice

Eigen::Isometry3d shifted(const Eigen::Isometry3d& T, double x_m, double y_m = 0.0) {
  return T * Eigen::Translation3d(x_m, y_m, 0.0);
}

reg::FeatureAlignment refinedAt(const Eigen::Isometry3d& T_target_source) {
  reg::FeatureAlignment alignment;
  alignment.coarse.reliable = true;
  alignment.refined.T_target_source = T_target_source;
  alignment.refined.fitness = 0.9;
  return alignment;
}

reg::SamplingConfig sampling() {
  reg::SamplingConfig s;
  s.voxel_m = 0.25;
  return s;
}

}  // namespace

TEST_CASE("the gate keeps a feature match within the guess's uncertainty and rejects one a period away") {
  const FeatureFallbackConfig config;
  const Eigen::Isometry3d T_guess =
      Eigen::Translation3d(5.0, 0.2, 0.0) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ());
  // 100 m of odometry since the anchors: sigma 2.01 m.
  const GuessUncertainty guess = odometryUncertainty(DegeneracyConfig{}, 100.0);
  REQUIRE(guess.sigma_m == Approx(2.01));

  const auto near = judgeFeatureAlignment(refinedAt(shifted(T_guess, 1.5, -0.5)), T_guess, guess, config);
  CHECK(near.verdict == FallbackVerdict::accepted);
  CHECK(near.gate_distance_sq == Approx(2.5 / (2.01 * 2.01)).epsilon(1e-6));
  for (double k : {-2.0, -1.0, 1.0, 2.0}) {
    INFO("aliased by " << k << " periods");
    const auto alias = judgeFeatureAlignment(refinedAt(shifted(T_guess, k * kPeriodM)), T_guess, guess, config);
    CHECK(alias.verdict == FallbackVerdict::aliased);
    CHECK(alias.gate_distance_sq > config.gate_chi2);
  }
  // A rotation far outside the guess's (20 deg sigma) is rejected too.
  const Eigen::Isometry3d T_turned = T_guess * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
  CHECK(judgeFeatureAlignment(refinedAt(T_turned), T_guess, guess, config).verdict == FallbackVerdict::aliased);
  // "No reliable match" stays that.
  auto failed = refinedAt(T_guess);
  failed.refined.failure = "no reliable match: too few inliers";
  CHECK(judgeFeatureAlignment(failed, T_guess, guess, config).verdict == FallbackVerdict::unreliable);
  // The gate's limit: once 4.1 sigmas exceed the period (500 m without an
  // anchor, sigma 10 m), an alias cannot be told from the guess.
  const GuessUncertainty lost = odometryUncertainty(DegeneracyConfig{}, 500.0);
  CHECK(judgeFeatureAlignment(refinedAt(shifted(T_guess, kPeriodM)), T_guess, lost, config).verdict ==
        FallbackVerdict::accepted);
}

TEST_CASE("a guess is poor when its uncertainty exceeds ICP's basin, and the gate's sigmas have a floor") {
  const FeatureFallbackConfig config;
  const DegeneracyConfig odometry;
  const double basin_m = reg::IcpConfig{}.max_correspondence_distance_m;           // 1 m
  CHECK_FALSE(guessIsPoor(odometryUncertainty(odometry, 1.0), basin_m, config));   // a keyframe step
  CHECK_FALSE(guessIsPoor(odometryUncertainty(odometry, 10.0), basin_m, config));  // 3 x 0.21 m
  CHECK(guessIsPoor(odometryUncertainty(odometry, 30.0), basin_m, config));        // 3 x 0.61 m
  // Over one metre the odometry claims 3 cm; the gate still admits 0.1 m.
  const GuessUncertainty step = odometryUncertainty(odometry, 1.0);
  const Eigen::Isometry3d T_guess = Eigen::Isometry3d::Identity();
  CHECK(gateDistanceSquared(T_guess, shifted(T_guess, 0.1), step, config) == Approx(1.0));
}

TEST_CASE("on the real KITTI pair the fallback accepts the match near the guess and rejects a period-off candidate") {
  const auto data = tslam::test::dataDir();
  if (!data) TSLAM_SKIP("KITTI pair not found (set TSLAM_DATA_DIR)");
  const auto dir = *data / "scans/kitti_pair";
  std::ifstream in(dir / "T_target_source.txt");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) in >> m(i / 4, i % 4);
  REQUIRE(in);
  const Eigen::Isometry3d T_truth(m);
  const auto source = reg::PreparedCloud::build(reg::readCloud(dir / "source.ply").cloud, sampling(), {});
  const auto target = reg::PreparedCloud::build(reg::readCloud(dir / "target.ply").cloud, sampling(), {});
  FeatureFallback fallback(FeatureFallbackConfig{}, reg::FeatureConfig{}, reg::IcpConfig{});
  const GuessUncertainty guess = odometryUncertainty(DegeneracyConfig{}, 50.0);  // sigma 1.01 m: poor

  // A guess 2 m and 10 deg off the truth: outside ICP's basin, inside the gate.
  const Eigen::Isometry3d T_rough = shifted(T_truth, 1.6, 1.2) * Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ());
  const auto right = fallback.align(1, source, 0, target, T_rough, guess, std::nullopt, true);
  INFO(right.result.failure);
  REQUIRE(right.verdict == FallbackVerdict::accepted);
  const auto e = reg::poseError(right.result.T_target_source, T_truth);
  CHECK(e.translation_m < 0.1);
  CHECK(e.rotation_deg < 0.5);

  // A candidate whose predicted pose is one period along: the clouds say
  // otherwise, and the gate rejects the (correct) feature match as an alias
  // of that prediction rather than moving the pose by 32 m.
  const auto aliased = fallback.align(1, source, 0, target, shifted(T_truth, kPeriodM), guess, std::nullopt, true);
  CHECK(aliased.verdict == FallbackVerdict::aliased);
  CHECK(aliased.gate_distance_sq > 500.0);

  // Unrelated clouds: no reliable match.
  reg::synthetic::ScanConfig scan;
  const auto room = reg::PreparedCloud::build(
      reg::synthetic::roomScan({10, 7, 3}, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1.2)), scan), sampling(), {});
  CHECK(fallback.align(2, room, 0, target, T_rough, guess, std::nullopt, false).verdict == FallbackVerdict::unreliable);

  const auto& stats = fallback.stats();
  CHECK(stats.tries == 3);
  CHECK(stats.poor_guess == 2);
  CHECK(stats.accepted == 1);
  CHECK(stats.rejected_aliased == 1);
  CHECK(stats.unreliable == 1);
  CHECK(stats.rejected_ambiguous == 0);
}

TEST_CASE("a survey with every guess flagged poor registers by features, gated, and keeps its accuracy") {
  tslam::test::TempDir dir;
  Config config;
  config.sim.world = "ring";
  config.sim.duration_s = 25.0;
  config.sim.camera.enabled = false;
  config.pipeline.feature_fallback.enabled = true;
  config.pipeline.feature_fallback.basin_sigmas = 1e6;  // every guess poor: features first everywhere
  SurveyOptions options;
  options.out_dir = dir.path();
  const SurveySummary s = runSimulatedSurvey(config, options);
  INFO(formatSummary(s));
  const auto& ff = s.pipeline.feature_fallback;
  INFO("tries " << ff.tries << " accepted " << ff.accepted << " unreliable " << ff.unreliable << " aliased "
                << ff.rejected_aliased << " ambiguous " << ff.rejected_ambiguous);
  CHECK(ff.tries >= s.keyframes - 1);  // every SMS match at least
  CHECK(ff.poor_guess == ff.tries);
  CHECK(ff.tries == ff.accepted + ff.unreliable + ff.rejected_aliased + ff.rejected_ambiguous);
  REQUIRE(s.error);
  CHECK(s.error->at("ggo").rms_m < 0.5);
  std::ifstream summary(dir / "summary.json");
  const std::string text((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  for (const char* key : {"\"feature_fallback\"", "\"tries\"", "\"accepted\"", "\"rejected_aliased\"", "\"unreliable\"",
                          "\"poor_guess\"", "\"rejected_ambiguous\""})
    CHECK(text.find(key) != std::string::npos);
}
