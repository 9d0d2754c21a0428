// The planar mode on a simulated 2D laser robot with known truth: a corridor
// loop written as a CARMEN log, run through runCarmenSurvey (EKF on odometry
// poses alone, planar normals, the 6-DoF graph held in the plane, a pose for
// every scan), scored against the truth.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "planar_world.hpp"
#include "test_support.hpp"
#include "tslam/app/carmen_survey.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"
#include "tslam/registration/prepared_cloud.hpp"

using namespace tslam;
using tslam::test::TempDir;

namespace {

app::eval::Trajectory toTrajectory(const std::vector<test::planar::Pose2d>& poses) {
  app::eval::Trajectory out;
  for (const auto& p : poses) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
    T.linear() = Eigen::AngleAxisd(p.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    out.push_back({*hal::carmen::parseTimestamp(test::planar::number(p.t)), T});
  }
  return out;
}

}  // namespace

TEST_CASE("planar normals lie in the scan plane across the wall, the 3D default is unchanged") {
  // An L of two walls at z = 0: x = 0..4 along y = 1, and y = 1..4 along x = 4.
  registration::PointCloud cloud;
  for (int i = 0; i <= 80; ++i) cloud.positions.emplace_back(0.05f * static_cast<float>(i), 1.0f, 0.0f);
  for (int i = 1; i <= 60; ++i) cloud.positions.emplace_back(4.0f, 1.0f + 0.05f * static_cast<float>(i), 0.0f);
  registration::NormalConfig config;
  config.k_neighbours = 8;
  const auto flat = registration::PreparedCloud::build(cloud, config);
  config.planar = true;
  const auto planar = registration::PreparedCloud::build(cloud, config);
  std::size_t on_first_wall = 0, on_second_wall = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& n = planar.normals()[i];
    CHECK(n.z() == 0.0f);
    const Eigen::Vector3f& p = cloud.positions[i];
    if (p.x() < 3.5f && p.x() > 0.5f) {  // away from the corner and the end
      CHECK(std::abs(n.y()) > 0.999f);
      CHECK(n.y() < 0.0f);  // faces the viewpoint at the origin
      CHECK(planar.planarity()[i] > 0.99f);
      CHECK(flat.planarity()[i] < 0.05f);  // a 3D fit of points on a line: no preferred normal
      ++on_first_wall;
    }
    if (p.y() > 1.5f && p.y() < 3.5f) {
      CHECK(std::abs(n.x()) > 0.999f);
      CHECK(planar.planarity()[i] > 0.99f);
      ++on_second_wall;
    }
  }
  CHECK(on_first_wall > 50);
  CHECK(on_second_wall > 30);
}

TEST_CASE("planar survey of a simulated corridor loop: every scan placed, in the plane, better than odometry") {
  const auto sim = test::planar::simulateLog();
  TempDir dir;
  const auto log = dir / "loop.clf";
  std::ofstream(log) << sim.text;
  app::SurveyOptions options;
  options.out_dir = dir / "run";
  app::CarmenOutputs outputs;
  const auto summary = app::runCarmenSurvey(app::Config{}, log, options, {}, &outputs);

  // About one keyframe per 0.5 m of the 44 m loop, plus the turns.
  CHECK(summary.keyframes > 80);
  CHECK(summary.keyframes < 140);
  INFO(app::formatSummary(summary));
  CHECK(summary.pipeline.sms_rejected_failed + summary.pipeline.sms_rejected_fitness < summary.keyframes / 20);
  CHECK(summary.pipeline.sms_rejected_plane == 0);
  CHECK(summary.pipeline.neighbour_edges > 0);

  const auto estimate = app::eval::readTumTrajectory(outputs.trajectory);
  REQUIRE(estimate.size() == sim.truth.size());
  CHECK(outputs.scans.keyframes == summary.keyframes);
  CHECK(outputs.scans.matched > 9 * outputs.scans.odometry);
  CHECK(app::eval::readTumTrajectory(outputs.keyframe_trajectory).size() == summary.keyframes);
  CHECK(std::filesystem::file_size(outputs.map_image) > 1000);

  // Out of plane: held level and at z = 0.
  for (const auto& p : estimate) {
    CHECK(std::abs(p.T_world_robot.translation().z()) < 0.01);
    CHECK(p.T_world_robot.linear().col(2).z() > std::cos(0.2 * std::numbers::pi / 180));
  }
  // In the plane: the first scan's pose onto the truth's, then compared.
  const auto truth = toTrajectory(sim.truth);
  const auto odometry = toTrajectory(sim.odometry);
  const auto slam = app::eval::computeAte(truth, estimate, app::eval::Alignment::origin);
  const auto odo = app::eval::computeAte(truth, odometry, app::eval::Alignment::origin);
  CHECK(slam.samples.size() == truth.size());
  CHECK(odo.translation_m.rmse > 1.0);  // 2 % scale and 1.5 deg/m: the loop does not close on odometry
  CHECK(slam.translation_m.rmse < 0.05);
  CHECK(slam.translation_m.max < 0.1);
  CHECK(slam.rotation_deg.rmse < 0.5);
}

TEST_CASE(
    "planar survey of a log stamped in bursts (intel's logger): stamps re-estimated, poses at the logged stamps") {
  // Every line of each second is stamped at the second's end, 0.1 ms apart:
  // five scans and ten odometry poses "within 1.5 ms", then nothing for 1 s.
  const auto sim = test::planar::simulateLog(7, 0.1, 1.0);
  TempDir dir;
  const auto log = dir / "bursty.clf";
  std::ofstream(log) << sim.text;
  const auto truth = toTrajectory(sim.truth);
  struct Run {
    app::eval::AteResult ate;
    nlohmann::json report;
  };
  auto run = [&](std::size_t retime_window_lines, const std::string& motion) {
    app::Config config;
    config.pipeline.motion = motion;
    app::SurveyOptions options;
    options.out_dir = dir / (motion + std::to_string(retime_window_lines));
    app::CarmenOutputs outputs;
    app::CarmenReplayOptions replay;
    replay.retime_window_lines = retime_window_lines;
    const auto summary = app::runCarmenSurvey(config, log, options, replay, &outputs);
    const auto estimate = app::eval::readTumTrajectory(outputs.trajectory);
    CHECK(estimate.size() == sim.truth.size());  // every scan, at its logged stamp
    Run r{app::eval::computeAte(truth, estimate, app::eval::Alignment::origin),
          nlohmann::json::parse(std::ifstream(options.out_dir / "carmen.json"))};
    UNSCOPED_INFO("retime " << retime_window_lines << ", motion " << motion << ": " << app::formatSummary(summary)
                            << "ATE rms " << r.ate.translation_m.rmse << " max " << r.ate.translation_m.max);
    return r;
  };
  // The default: stamps re-estimated in file order, the EKF's motion.
  const Run retimed = run(app::CarmenReplayOptions{}.retime_window_lines, "ekf");
  CHECK(retimed.ate.samples.size() == truth.size());
  CHECK(retimed.ate.translation_m.rmse < 0.05);
  CHECK(retimed.ate.translation_m.max < 0.1);
  CHECK(retimed.ate.rotation_deg.rmse < 0.5);
  CHECK(retimed.report["retiming"]["shifted_over_50ms"].get<std::size_t>() > 100);
  // At the logged stamps the filter reads "0.1 m in 0.1 ms"; the odometry
  // poses themselves are still right scan by scan.
  const Run logged = run(0, "ekf");
  CHECK(logged.report["retiming"]["window_lines"] == 0);
  CHECK(logged.ate.translation_m.rmse > 2 * retimed.ate.translation_m.rmse);
  const Run logged_odometry = run(0, "odometry");
  CHECK(logged_odometry.ate.translation_m.rmse < 0.05);
  CHECK(logged_odometry.ate.translation_m.max < 0.1);
}
