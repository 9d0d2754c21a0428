// The pipeline end to end on a short simulated stretch of the ring: a few
// hundred metres with a section door. The full-ring figures are benchmarks.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>

#include "test_support.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/export/run_folder.hpp"
#include "tslam/app/survey.hpp"
#include "tslam/registration/cloud_io.hpp"

using namespace tslam::app;

namespace {

Config shortRing() {
  Config config;
  config.sim.world = "ring";
  config.sim.duration_s = 140.0;  // ~200 m
  config.sim.ring.door_spacing_m = 120.0;
  config.sim.ring.door_spacing_jitter_m = 10.0;
  config.sim.camera.enabled = false;  // LIDAR survey: the camera only costs time here
  return config;
}

// Path length of a trajectory up to time t.
double pathLength(const eval::Trajectory& trajectory, tslam::hal::Time t) {
  double length = 0.0;
  for (std::size_t i = 1; i < trajectory.size() && trajectory[i].stamp <= t; ++i)
    length += (trajectory[i].T_world_robot.translation() - trajectory[i - 1].T_world_robot.translation()).norm();
  return length;
}

// The stamp of the last keyframe anchored at a door.
tslam::hal::Time lastAnchorStamp(const std::filesystem::path& keyframes_csv) {
  double t_s = 0.0;
  for (const auto& k : exports::readKeyframes(keyframes_csv))
    if (!k.door_id.empty()) t_s = k.t_s;
  return tslam::hal::timeFromSeconds(t_s);
}

// The room's 4-lane zig-zag back to the start, 31.6 m, with the given cloud source.
Config room(const std::string& cloud_source) {
  Config config;
  config.sim.world = "room";
  config.sim.duration_s = 80.0;
  config.pipeline.cloud_source = cloud_source;
  config.sim.camera.enabled = cloud_source == "camera";  // with the camera, VO in the EKF as well
  return config;
}

// Runs the simulated survey of `config` with its outputs in `dir`.
SurveySummary surveyInto(const Config& config, const tslam::test::TempDir& dir) {
  SurveyOptions options;
  options.out_dir = dir.path();
  return runSimulatedSurvey(config, options);
}

}  // namespace

TEST_CASE("a short simulated survey anchors at its doors and the graph beats both open chains") {
  tslam::test::TempDir dir;
  const SurveySummary s = surveyInto(shortRing(), dir);
  INFO(formatSummary(s));
  CHECK(s.distance_m > 150.0);
  CHECK(s.keyframes > 50);
  CHECK(s.doors_anchored >= 1);
  CHECK(s.doors.missed == 0);
  REQUIRE(s.error);
  // The floors (0.20 m rms, 0.50 m max): met on this stretch with a
  // wide margin and over the full ring (both runs' figures: docs/benchmarks.md,
  // Pipeline); the graph must also beat the EKF it starts from.
  CHECK(s.error->at("ggo").rms_m < 0.20);
  CHECK(s.error->at("ggo").max_m < 0.50);
  CHECK(s.error->at("ggo").rms_m < s.error->at("ekf").rms_m);
  CHECK(s.error->at("ggo").rms_m < s.error->at("sms").rms_m);
  // The SMS chain, its tilt the EKF's (gravity) and its heading the matches',
  // beats the EKF it refines (with the matches' own tilt it did not: the
  // default run's SMS was 54 m rms against the EKF's 21 m).
  CHECK(s.error->at("sms").rms_m < s.error->at("ekf").rms_m);
  CHECK(s.error->at("sms").max_m < s.error->at("ekf").max_m);
  // Every edge is scored against the truth, per kind.
  REQUIRE(s.edge_consistency.count("sms") == 1);
  CHECK(s.edge_consistency.at("sms").edges == s.keyframes - 1);
  REQUIRE(s.edge_consistency.count("neighbour") == 1);
  CHECK(s.edge_consistency.at("neighbour").edges + s.edge_consistency.count("loop") > 0);
  CHECK(s.edge_consistency.at("sms").mean_nees > 0.0);
  CHECK(s.edge_consistency.at("sms").mean_rank > 0.0);
  CHECK_THAT(formatSummary(s), Catch::Contains("edge NEES"));
  // The consistency figure needs no truth: scored on the final map, and said.
  CHECK(s.map_consistency.points_scored > 1000);
  CHECK(std::isfinite(s.map_consistency.mean_entropy));
  CHECK_THAT(formatSummary(s), Catch::Contains("map entropy"));
  for (const char* file : {"trajectory_ekf.tum", "trajectory_sms.tum", "trajectory_ggo.tum", "graph.g2o",
                           "summary.json", "keyframes.csv", "radiation_readings.csv", "config.yaml"})
    CHECK(std::filesystem::exists(dir / file));
  // The simulator's truth is kept in the run folder (what `export` compares against).
  for (const char* file : {"groundtruth.tum", "landmarks.yaml", "monitors.csv", "monitors_truth.csv", "world.yaml"})
    CHECK(std::filesystem::exists(dir / "sim" / file));
  CHECK(eval::readTumTrajectory(dir / "sim" / "groundtruth.tum").size() > 100);
  const auto ggo = eval::readTumTrajectory(dir / "trajectory_ggo.tum");
  CHECK(ggo.size() == s.keyframes);
  // The effective configuration written with the run reads back.
  CHECK_NOTHROW(loadConfig(dir / "config.yaml"));
  // The anchors calibrate the odometry's scale: the true path over the EKF's
  // up to the last anchor (the simulator's wheels are 0.5 % off each).
  const auto anchor = lastAnchorStamp(dir / "keyframes.csv");
  const double true_scale = pathLength(eval::readTumTrajectory(dir / "sim" / "groundtruth.tum"), anchor) /
                            pathLength(eval::readTumTrajectory(dir / "trajectory_ekf.tum"), anchor);
  INFO("odometry scale " << s.pipeline.odometry_scale << ", true " << true_scale);
  CHECK(s.pipeline.odometry_scale != 1.0);
  CHECK(s.pipeline.odometry_scale == Approx(true_scale).margin(0.001));
}

TEST_CASE("in the room the graph starts level at the charging station and the zig-zag returns within 5 cm") {
  tslam::test::TempDir dir;
  const SurveySummary s = surveyInto(room("lidar"), dir);
  INFO(formatSummary(s));
  REQUIRE(s.error);
  // The start vertex has the station's tilt, not the EKF's first, unlevelled
  // estimate (1.5 deg of pitch; with it: max 0.083 m, 5 cm of it height).
  const auto truth = eval::readTumTrajectory(dir / "sim" / "groundtruth.tum");
  const auto ggo = eval::readTumTrajectory(dir / "trajectory_ggo.tum");
  REQUIRE(!truth.empty());
  REQUIRE(!ggo.empty());
  const auto up_in_robot = [](const eval::StampedPose& p) {
    return Eigen::Vector3d(p.T_world_robot.linear().transpose() * Eigen::Vector3d::UnitZ());
  };
  const double start_tilt_rad = std::acos(std::min(1.0, up_in_robot(truth.front()).dot(up_in_robot(ggo.front()))));
  CHECK(start_tilt_rad < 1e-6);
  // So does the SMS chain: from the EKF's first tilt it would carry the 1.5
  // deg into every increment after it.
  const auto sms = eval::readTumTrajectory(dir / "trajectory_sms.tum");
  REQUIRE(!sms.empty());
  CHECK(std::acos(std::min(1.0, up_in_robot(truth.front()).dot(up_in_robot(sms.front())))) < 1e-6);
  // The floor for the LIDAR in the room (measured: max 0.035 m).
  CHECK(s.error->at("ggo").max_m < 0.05);
  CHECK(s.error->at("ggo").rms_m < s.error->at("ekf").rms_m);
}

TEST_CASE("in the room with the RGB-D camera as the cloud source, the zig-zag returns within 10 cm") {
  tslam::test::TempDir dir;
  const SurveySummary s = surveyInto(room("camera"), dir);
  INFO(formatSummary(s));
  REQUIRE(s.error);
  // The camera sees a 65 deg wedge of the room, so two views of a U-turn
  // overlap in part. Source points past the target's view were matched to
  // the next wall round a corner and pulled the match along it (ICP slid
  // 5-6 cm; rule (a)'s chi-square gate dropped 12 of 137 increments; GGO
  // 0.064 / 0.116 m). With the normal-angle check and every 2nd depth pixel
  // none of those slides is left (0 dropped): GGO 0.031 / 0.057 m here, max
  // at most 0.092 m over seeds 1-12.
  CHECK(s.error->at("ggo").rms_m < s.error->at("ekf").rms_m);
  CHECK(s.error->at("ggo").rms_m < s.error->at("sms").rms_m);
  CHECK(s.error->at("ggo").max_m < 0.10);  // the floor
}

TEST_CASE("a stop request ends the survey cleanly with its outputs written") {
  tslam::test::TempDir dir;
  std::atomic<bool> stop{false};
  SurveyOptions options;
  options.out_dir = dir.path();
  options.stop = &stop;
  options.progress = [&](double fraction) {
    if (fraction > 0.3) stop = true;
  };
  Config config = shortRing();
  const SurveySummary s = runSimulatedSurvey(config, options);
  CHECK(s.stopped_early);
  CHECK(s.duration_s < 0.5 * config.sim.duration_s);
  CHECK(s.keyframes > 5);
  CHECK(std::filesystem::exists(dir / "summary.json"));
  CHECK(eval::readTumTrajectory(dir / "trajectory_ggo.tum").size() == s.keyframes);
}

TEST_CASE("a keyframe cloud merges the scans taken since the previous keyframe") {
  auto keyframeCloudSize = [](int accumulate_scans) {
    tslam::test::TempDir dir;
    Config config = shortRing();
    config.sim.duration_s = 8.0;
    config.pipeline.accumulate_scans = accumulate_scans;
    surveyInto(config, dir);
    // Keyframe 3 is taken while cruising, ~7 scans after keyframe 2.
    return tslam::registration::readCloud(dir / "keyframes" / "kf_000003.ply").cloud.size();
  };
  const std::size_t single = keyframeCloudSize(1), merged = keyframeCloudSize(8);
  INFO("points: single scan " << single << ", merged " << merged);
  CHECK(merged > 3 * single / 2);  // voxel-sampled: ~1.9x measured
}
