// Loops on a simulated 2D laser robot with CARMEN-like noise: odometry 5 %
// long with 1 deg per metre of heading drift, a laser with a 50 m maximum
// range looking through open doorways into nothing. Scored by the relation
// metric (Kümmerle et al. 2009) against the simulator's truth, on relations
// that span the loop, as the Freiburg relation files do.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "planar_world.hpp"
#include "test_support.hpp"
#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"

using namespace tslam;
using Catch::Contains;
using tslam::test::TempDir;

namespace {

Eigen::Isometry3d poseOf(const test::planar::Pose2d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
  T.linear() = Eigen::AngleAxisd(p.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

hal::Time stampOf(const test::planar::Pose2d& p) { return *hal::carmen::parseTimestamp(test::planar::number(p.t)); }

// Relations from the truth: each scan to the one 10 scans on (the local
// chain) and to the scan of the first lap nearest to it, where the second
// lap passes it again (across the loop).
std::vector<app::eval::Relation> truthRelations(const std::vector<test::planar::Pose2d>& truth, std::size_t lap_scans) {
  std::vector<app::eval::Relation> out;
  for (std::size_t i = 0; i + 10 < truth.size(); i += 5)
    out.push_back({stampOf(truth[i]), stampOf(truth[i + 10]), poseOf(truth[i]).inverse() * poseOf(truth[i + 10]), 0});
  for (std::size_t j = lap_scans; j < truth.size(); j += 5) {
    std::size_t nearest = 0;
    for (std::size_t i = 0; i < lap_scans; ++i)
      if (std::hypot(truth[i].x - truth[j].x, truth[i].y - truth[j].y) <
          std::hypot(truth[nearest].x - truth[j].x, truth[nearest].y - truth[j].y))
        nearest = i;
    out.push_back({stampOf(truth[nearest]), stampOf(truth[j]), poseOf(truth[nearest]).inverse() * poseOf(truth[j]), 0});
  }
  return out;
}

test::planar::PlanarWorld carmenLike(int sides) {
  test::planar::PlanarWorld world;
  world.sides = sides;
  world.open_doorways = true;
  world.odometry_scale = 1.05;
  world.yaw_drift_deg_per_m = 1.0;
  world.max_range_m = 50.0;
  world.no_return_m = 50.0;  // a SICK LMS set to 50 m writes its maximum for nothing seen
  return world;
}

// The loop machinery of issue 28, off in the planar profile (on the real
// logs it did not sharpen every map: docs/benchmarks.md, Real data): the
// correlative search over the candidate's submap from 30 m of path on, with
// the drift of scan-matched wheel odometry, and the false-loop check and
// graduated DCS before each batch solve. The profile does not set these
// keys, so they survive it.
app::Config withLoopMachinery() {
  app::Config config;
  auto& lc = config.pipeline.loop_closure;
  lc.matcher = "correlative";
  lc.min_path_m = 30.0;
  lc.drift_along_per_m = 0.01;
  lc.drift_heading_deg_per_m = 0.05;
  config.graph.check_loop_consistency = true;
  config.graph.graduate_dcs = true;
  return config;
}

}  // namespace

TEST_CASE("twice around a loop with 5 % odometry drift and a 50 m laser: the loop closes within 5 cm") {
  const auto sim = test::planar::simulateLog(11, 0.1, 0.0, carmenLike(8));
  TempDir dir;
  const auto log = dir / "loops.clf";
  std::ofstream(log) << sim.text;
  app::SurveyOptions options;
  options.out_dir = dir / "run";
  app::CarmenOutputs outputs;
  const auto summary = app::runCarmenSurvey(withLoopMachinery(), log, options, {}, &outputs);
  const std::string printed = app::formatSummary(summary);
  INFO(printed);

  // The no-return readings (through the doorways) are dropped and said so.
  const auto report = nlohmann::json::parse(std::ifstream(options.out_dir / "carmen.json"));
  CHECK(report["no_return_readings"].get<std::size_t>() > 1000);
  CHECK(report["maximum_range_from_log_m"].get<double>() == Approx(50.0));
  CHECK_THAT(printed, Contains("as no return (at the scan's maximum range: 50.00 m"));

  CHECK(summary.loop_closures > 10);
  const auto estimate = app::eval::readTumTrajectory(outputs.trajectory);
  const auto relations = truthRelations(sim.truth, sim.truth.size() / 2);
  const auto slam = app::eval::evaluateRelations(estimate, relations);
  app::eval::Trajectory odometry;
  for (const auto& p : sim.odometry) odometry.push_back({stampOf(p), poseOf(p)});
  const auto odo = app::eval::evaluateRelations(odometry, relations);
  INFO("relation error " << slam.translation_m.mean << " m mean, " << slam.max_translation_m << " m max, "
                         << slam.rotation_deg.mean << " deg; odometry " << odo.translation_m.mean << " m");
  CHECK(slam.missing == 0);
  CHECK(odo.translation_m.mean > 1.0);  // 5 % and 1 deg/m: the odometry does not close the loop
  CHECK(slam.translation_m.mean < 0.05);
  CHECK(slam.max_translation_m < 0.15);
  CHECK(slam.rotation_deg.mean < 0.5);
  CHECK(std::isfinite(summary.map_consistency.mean_entropy));
}

TEST_CASE("a log that never returns to a place runs and says no loop was closed") {
  const auto sim = test::planar::simulateLog(12, 0.1, 0.0, carmenLike(2));
  TempDir dir;
  const auto log = dir / "open.clf";
  std::ofstream(log) << sim.text;
  app::SurveyOptions options;
  options.out_dir = dir / "run";
  const auto summary = app::runCarmenSurvey(withLoopMachinery(), log, options);
  CHECK(summary.keyframes > 30);
  CHECK(summary.loop_closures == 0);
  CHECK_THAT(app::formatSummary(summary), Contains("(no loop closed"));
  CHECK(std::isfinite(summary.map_consistency.mean_entropy));
}
