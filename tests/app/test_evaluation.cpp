#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"
#include "tslam/app/edge_consistency.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/geometry/lie.hpp"
#include "tslam/app/map_image.hpp"

using namespace tslam::app;
using namespace tslam::app::eval;
using Catch::Contains;
using tslam::hal::timeFromNanoseconds;
using tslam::hal::timeFromSeconds;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d planar(double x, double y, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  T.linear() = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// Poses one second apart from t = 100 s.
Trajectory trajectoryOf(const std::vector<Eigen::Isometry3d>& poses) {
  Trajectory t;
  for (std::size_t i = 0; i < poses.size(); ++i) t.push_back({timeFromSeconds(100.0 + double(i)), poses[i]});
  return t;
}

// An L-shaped path, 3 m along x then 2 m along y (not all on one line).
std::vector<Eigen::Isometry3d> lPath() {
  return {planar(0, 0, 0), planar(1, 0, 0), planar(2, 0, 0), planar(3, 0, 90), planar(3, 1, 90), planar(3, 2, 90)};
}

Trajectory transformed(const Trajectory& t, const Eigen::Isometry3d& T, double scale = 1.0) {
  Trajectory out = t;
  for (auto& p : out) {
    p.T_world_robot.translation() = scale * (T.linear() * p.T_world_robot.translation()) + T.translation();
    p.T_world_robot.linear() = T.linear() * p.T_world_robot.linear();
  }
  return out;
}

}  // namespace

TEST_CASE("TUM trajectories round-trip with exact nanosecond stamps") {
  tslam::test::TempDir dir;
  Trajectory t;
  t.push_back({timeFromNanoseconds(976052857337530123), planar(1.5, -2.25, 30)});
  t.push_back({timeFromNanoseconds(976052857437530000), planar(2.0, -2.0, -170)});
  writeTumTrajectory(dir / "t.tum", t);
  const Trajectory back = readTumTrajectory(dir / "t.tum");
  REQUIRE(back.size() == 2);
  CHECK(back[0].stamp == t[0].stamp);
  CHECK(back[1].stamp == t[1].stamp);
  CHECK(back[0].T_world_robot.isApprox(t[0].T_world_robot, 1e-8));
  CHECK(back[1].T_world_robot.isApprox(t[1].T_world_robot, 1e-8));
  CHECK_THAT(tslam::test::readFile(dir / "t.tum"), Contains("976052857.337530123 1.5 -2.25 0 "));
}

TEST_CASE("bad TUM files are rejected naming file and line") {
  const std::string good = "# comment\n1.0 0 0 0 0 0 0 1\n";
  CHECK_THROWS_WITH(parseTumTrajectory(good + "2.0 0 0 0 0 0 1\n", "t.tum"),
                    Contains("t.tum:3: expected 8 fields") && Contains("found 7"));
  CHECK_THROWS_WITH(parseTumTrajectory(good + "1.0 0 0 0 0 0 0 1\n", "t.tum"),
                    Contains("t.tum:3: timestamp does not increase"));
  CHECK_THROWS_WITH(parseTumTrajectory(good + "2.0 0 0 0 0 0 0 2\n", "t.tum"),
                    Contains("t.tum:3: quaternion norm is 2"));
  CHECK_THROWS_WITH(parseTumTrajectory(good + "2.0 0 nan 0 0 0 0 1\n", "t.tum"),
                    Contains("t.tum:3: ty is 'nan': not a finite number"));
  CHECK_THROWS_WITH(readTumTrajectory("/nonexistent/t.tum"), Contains("/nonexistent/t.tum: cannot open"));
}

TEST_CASE("poseAt: nearest within tolerance, interpolated inside small gaps, nothing outside") {
  const Trajectory t = trajectoryOf({planar(0, 0, 0), planar(2, 0, 90), planar(10, 0, 90)});
  LookupOptions options;
  options.max_interpolation_gap_s = 1.5;
  CHECK(poseAt(t, timeFromSeconds(100.0), options)->isApprox(planar(0, 0, 0)));
  CHECK(poseAt(t, timeFromSeconds(101.0005), options)->isApprox(planar(2, 0, 90)));  // within 1 ms
  const auto half = poseAt(t, timeFromSeconds(100.5), options);
  REQUIRE(half);
  CHECK(half->isApprox(planar(1, 0, 45), 1e-9));
  CHECK(poseAt(t, timeFromSeconds(100.25), options)->isApprox(planar(0.5, 0, 22.5), 1e-9));
  CHECK_FALSE(poseAt(t, timeFromSeconds(99.0), options));   // before the first pose
  CHECK_FALSE(poseAt(t, timeFromSeconds(102.5), options));  // after the last
  options.max_interpolation_gap_s = 0.5;
  CHECK_FALSE(poseAt(t, timeFromSeconds(100.5), options));  // gap of 1 s too large
  options.interpolate = false;
  options.max_interpolation_gap_s = 10;
  CHECK_FALSE(poseAt(t, timeFromSeconds(100.5), options));
}

TEST_CASE("ATE without alignment: hand-computed statistics of known errors") {
  const Trajectory truth = trajectoryOf(lPath());
  Trajectory estimate = truth;
  const double dy[] = {0.0, 0.1, 0.2, 0.5, 0.0, 0.0};
  for (std::size_t i = 0; i < estimate.size(); ++i) estimate[i].T_world_robot.translation().y() += dy[i];
  estimate[2].T_world_robot.linear() = planar(0, 0, 2.0).linear();  // 2 deg yaw error at pose 2
  const AteResult r = computeAte(truth, estimate, Alignment::none);
  // errors 0, 0.1, 0.2, 0.5, 0, 0: mean 0.8/6, rmse sqrt(0.30/6), median 0.05
  CHECK(r.translation_m.count == 6);
  CHECK(r.translation_m.mean == Approx(0.8 / 6));
  CHECK(r.translation_m.rmse == Approx(std::sqrt(0.30 / 6)));
  CHECK(r.translation_m.median == Approx(0.05));
  CHECK(r.translation_m.max == Approx(0.5));
  CHECK(r.translation_m.std_dev == Approx(std::sqrt(0.30 / 6 - (0.8 / 6) * (0.8 / 6))));
  CHECK(r.rotation_deg.max == Approx(2.0));
  CHECK(r.rotation_deg.mean == Approx(2.0 / 6));
  CHECK(r.samples.back().distance_travelled_m == Approx(5.0));
}

TEST_CASE("ATE alignment removes exactly the transform each mode models") {
  const Trajectory truth = trajectoryOf(lPath());
  const Eigen::Isometry3d T_est_truth = planar(5, -3, 90);
  const Trajectory moved = transformed(truth, T_est_truth);
  CHECK(computeAte(truth, moved, Alignment::none).translation_m.max > 1.0);
  CHECK(computeAte(truth, moved, Alignment::origin).translation_m.max == Approx(0.0).margin(1e-9));
  CHECK(computeAte(truth, moved, Alignment::se2).translation_m.max == Approx(0.0).margin(1e-9));
  const AteResult se3 = computeAte(truth, moved, Alignment::se3);
  CHECK(se3.translation_m.max == Approx(0.0).margin(1e-9));
  CHECK(se3.rotation_deg.max == Approx(0.0).margin(1e-6));
  CHECK(se3.transform.T_truth_estimate.isApprox(T_est_truth.inverse(), 1e-9));

  // A half-size copy: only sim3 undoes it, finding scale 2.
  const Trajectory shrunk = transformed(truth, planar(1, 1, 30), 0.5);
  CHECK(computeAte(truth, shrunk, Alignment::se3).translation_m.rmse > 0.3);
  const AteResult sim3 = computeAte(truth, shrunk, Alignment::sim3);
  CHECK(sim3.transform.scale == Approx(2.0));
  CHECK(sim3.translation_m.max == Approx(0.0).margin(1e-9));

  // A copy lifted 1 m in z: se2 leaves the 1 m, se3 removes it.
  Eigen::Isometry3d lift = Eigen::Isometry3d::Identity();
  lift.translation().z() = 1.0;
  const Trajectory lifted = transformed(truth, lift);
  CHECK(computeAte(truth, lifted, Alignment::se2).translation_m.mean == Approx(1.0));
  CHECK(computeAte(truth, lifted, Alignment::se3).translation_m.mean == Approx(0.0).margin(1e-9));
}

TEST_CASE("ATE reports what it cannot do: too few poses, collinear se3, no common stamps") {
  const Trajectory line = trajectoryOf({planar(0, 0, 0), planar(1, 0, 0), planar(2, 0, 0)});
  CHECK_THROWS_WITH(computeAte(line, line, Alignment::se3), Contains("not all on one line"));
  CHECK_NOTHROW(computeAte(line, line, Alignment::se2));
  Trajectory later = line;
  for (auto& p : later) p.stamp += tslam::hal::fromSeconds(50.0);
  CHECK_THROWS_WITH(computeAte(line, later, Alignment::none), Contains("only 0 of 3 estimated poses"));
}

TEST_CASE("RPE over metres, seconds and frames on a run with 10 % scale drift") {
  std::vector<Eigen::Isometry3d> truth_poses, estimate_poses;
  for (int i = 0; i < 10; ++i) {
    truth_poses.push_back(planar(i, 0, 0));
    estimate_poses.push_back(planar(1.1 * i, 0, 0));
  }
  const Trajectory truth = trajectoryOf(truth_poses), estimate = trajectoryOf(estimate_poses);
  const RpeResult metres = computeRpe(truth, estimate, 2.0, DeltaUnit::metres);
  CHECK(metres.translation_m.count == 8);
  CHECK(metres.translation_m.mean == Approx(0.2));
  CHECK(metres.translation_m.std_dev == Approx(0.0).margin(1e-9));
  REQUIRE(metres.drift_percent);
  CHECK(*metres.drift_percent == Approx(10.0));
  const RpeResult seconds = computeRpe(truth, estimate, 3.0, DeltaUnit::seconds);
  CHECK(seconds.translation_m.count == 7);
  CHECK(seconds.translation_m.rmse == Approx(0.3));
  CHECK_FALSE(seconds.drift_percent);
  const RpeResult frames = computeRpe(truth, estimate, 1.0, DeltaUnit::frames);
  CHECK(frames.translation_m.count == 9);
  CHECK(frames.translation_m.max == Approx(0.1));
  CHECK(frames.rotation_deg.max == Approx(0.0).margin(1e-9));
  CHECK_THROWS_WITH(computeRpe(truth, estimate, 50.0, DeltaUnit::metres), Contains("no pair of associated poses"));
}

TEST_CASE("RPE sees a heading error between the compared poses") {
  const Trajectory truth = trajectoryOf({planar(0, 0, 0), planar(1, 0, 0), planar(2, 0, 0)});
  const Trajectory estimate = trajectoryOf({planar(0, 0, 0), planar(1, 0, 3), planar(2, 0, 3)});
  const RpeResult r = computeRpe(truth, estimate, 1.0, DeltaUnit::frames);
  CHECK(r.rotation_deg.max == Approx(3.0));
  CHECK(r.rotation_deg.min == Approx(0.0).margin(1e-9));
}

TEST_CASE("error versus distance travelled, in bins") {
  std::vector<Eigen::Isometry3d> truth_poses, estimate_poses;
  for (int i = 0; i < 10; ++i) {
    truth_poses.push_back(planar(i, 0, 0));
    estimate_poses.push_back(planar(i, 0.01 * i, 0));
  }
  const AteResult ate = computeAte(trajectoryOf(truth_poses), trajectoryOf(estimate_poses), Alignment::none);
  const auto bins = errorVersusDistance(ate, 5.0);
  REQUIRE(bins.size() == 2);
  CHECK(bins[0].from_m == 0.0);
  CHECK(bins[0].translation_m.count == 5);
  CHECK(bins[0].translation_m.mean == Approx(0.02));
  CHECK(bins[1].translation_m.mean == Approx(0.07));
  CHECK(bins[1].translation_m.max == Approx(0.09));
}

TEST_CASE("relation metric (Kuemmerle et al. 2009) on a trajectory with known errors") {
  // Estimated poses at t = 100..103 s; the relations say where they should be.
  const Trajectory estimate = trajectoryOf({planar(0, 0, 0), planar(1, 0, 0), planar(2, 0, 90), planar(2, 1, 90)});
  const std::string relations_text =
      "# timestamp1 timestamp2 x y z roll pitch yaw\n"
      "100.000000 101.000000 1.1 0 0 0 0 0\n"               // estimate 1.0 m: 0.1 m short
      "101.000000 102.000000 1.0 0.2 0 0 0 1.5707963268\n"  // estimate y 0.0: 0.2 m off
      "100.000000 103.000000 2.0 1.0 0 0 0 1.3962634016\n"  // 80 deg, estimate 90: 10 deg off
      "102.000000 103.000000 1.0 0 0 0 0 0\n"               // exact
      "102.000000 250.000000 1.0 0 0 0 0 0\n";              // no pose at 250 s
  const auto relations = parseRelations(relations_text, "r.relations");
  REQUIRE(relations.size() == 5);
  CHECK(relations[2].line == 4);
  const RelationResult r = evaluateRelations(estimate, relations);
  CHECK(r.relations == 5);
  CHECK(r.used == 4);
  CHECK(r.missing == 1);
  REQUIRE(r.missing_stamps.size() == 1);
  CHECK(r.missing_stamps[0] == timeFromSeconds(250.0));
  // translational errors 0.1, 0.2, 0, 0; rotational 0, 0, 10, 0 deg
  CHECK(r.translation_m.mean == Approx(0.075));
  CHECK(r.translation_m.std_dev == Approx(std::sqrt(0.0125 - 0.075 * 0.075)));
  CHECK(r.translation_squared_m2.mean == Approx(0.0125));
  CHECK(r.translation_squared_m2.std_dev == Approx(std::sqrt(0.000425 - 0.0125 * 0.0125)));
  CHECK(r.rotation_deg.mean == Approx(2.5));
  CHECK(r.rotation_deg.std_dev == Approx(std::sqrt(18.75)));
  CHECK(r.rotation_squared_deg2.mean == Approx(25.0));
  CHECK(r.rotation_squared_deg2.std_dev == Approx(std::sqrt(1875.0)));
  CHECK(r.max_translation_m == Approx(0.2));
  CHECK(r.max_rotation_deg == Approx(10.0));
}

TEST_CASE("relations: roll/pitch/yaw order, malformed files and nothing to evaluate") {
  const auto r = parseRelations("1 2 0 0 0 0.1 0.2 0.3\n", "r");
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  CHECK(r[0].T_1_2.linear().isApprox(expected));
  CHECK_THROWS_WITH(parseRelations("1 2 0 0 0 0 0 0\n1 2 3\n", "r.relations"),
                    Contains("r.relations:2: expected 8 fields"));
  CHECK_THROWS_WITH(parseRelations("1 x 0 0 0 0 0 0\n", "r.relations"), Contains("r.relations:1: timestamp2 is 'x'"));
  const Trajectory estimate = trajectoryOf({planar(0, 0, 0), planar(1, 0, 0)});
  CHECK_THROWS_WITH(evaluateRelations(estimate, parseRelations("5 6 0 0 0 0 0 0\n", "r")),
                    Contains("none of the 1 relations"));
}

namespace {

// A planar laser in a 10 m x 6 m room (walls at x = 0, 10 and y = 0, 6):
// 360 beams, the range to the wall each one hits.
std::vector<Eigen::Vector3f> roomScan(const Eigen::Isometry3d& T_world_sensor) {
  std::vector<Eigen::Vector3f> points;
  const Eigen::Vector2d origin = T_world_sensor.translation().head<2>();
  const double heading = std::atan2(T_world_sensor.linear()(1, 0), T_world_sensor.linear()(0, 0));
  for (int i = 0; i < 360; ++i) {
    const double a = heading + i * kDeg;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    double range = 1e9;
    if (d.x() > 1e-9) range = std::min(range, (10.0 - origin.x()) / d.x());
    if (d.x() < -1e-9) range = std::min(range, -origin.x() / d.x());
    if (d.y() > 1e-9) range = std::min(range, (6.0 - origin.y()) / d.y());
    if (d.y() < -1e-9) range = std::min(range, -origin.y() / d.y());
    points.emplace_back(static_cast<float>(range * std::cos(i * kDeg)), static_cast<float>(range * std::sin(i * kDeg)),
                        0.f);
  }
  return points;
}

std::uint8_t greyAt(const MapImage& image, double x, double y) {
  const cv::Point p = image.pixelOf(x, y);
  return image.bgr.at<cv::Vec3b>(p)[0];
}

// The darkest cell within one cell of (x, y): a wall exactly on a cell
// border may land on either side.
std::uint8_t darkestNear(const MapImage& image, double x, double y) {
  std::uint8_t darkest = 255;
  const double r = image.resolution_m;
  for (double dx : {-r, 0.0, r})
    for (double dy : {-r, 0.0, r}) darkest = std::min(darkest, greyAt(image, x + dx, y + dy));
  return darkest;
}

}  // namespace

TEST_CASE("map image: walls dark where the room's walls are, inside free, outside unknown") {
  MapImageOptions options;
  options.draw_trajectory = false;
  MapImageBuilder builder(options);
  for (const auto& T : {planar(2, 3, 0), planar(5, 2, 40), planar(8, 4, -120)}) builder.addScan(T, roomScan(T));
  const MapImage image = builder.render();
  CHECK(image.scans == 3);
  CHECK(image.points == 3 * 360);
  CHECK(image.resolution_m == 0.05);
  // 10 m x 6 m + 2 x 1 m margin at 5 cm; float points may reach a hair past a wall
  CHECK((image.bgr.cols == 240 || image.bgr.cols == 241));
  CHECK((image.bgr.rows == 160 || image.bgr.rows == 161));
  // Along each wall, away from the corners, the cells are hit (dark).
  for (double x : {1.0, 3.0, 5.0, 7.0, 9.0}) {
    INFO("x " << x);
    CHECK(darkestNear(image, x, 0.0) < 80);
    CHECK(darkestNear(image, x, 6.0) < 80);
  }
  for (double y : {1.0, 3.0, 5.0}) {
    INFO("y " << y);
    CHECK(darkestNear(image, 0.0, y) < 80);
    CHECK(darkestNear(image, 10.0, y) < 80);
  }
  CHECK(greyAt(image, 5.0, 3.0) == 255);  // free: beams crossed it, none ended there
  CHECK(greyAt(image, 3.0, 4.5) == 255);
  CHECK(greyAt(image, -0.5, 3.0) == 205);  // behind the wall: never seen
  CHECK(greyAt(image, 5.0, 6.6) == 205);
}

TEST_CASE("map image: written as a PNG, trajectory drawn, 3D points filtered by height") {
  tslam::test::TempDir dir;
  MapImageOptions options;
  options.max_z_m = 2.0;
  MapImageBuilder builder(options);
  const Eigen::Isometry3d T = planar(5, 3, 0);
  std::vector<Eigen::Vector3f> points = roomScan(T);
  const std::size_t wall_points = points.size();
  points.emplace_back(1.0f, 1.0f, 2.5f);  // a ceiling point, above the band
  builder.addScan(T, points);
  builder.addScan(planar(6, 3, 0), roomScan(planar(6, 3, 0)));
  const MapImage image = builder.render();
  CHECK(image.points == 2 * wall_points);
  const cv::Vec3b start = image.bgr.at<cv::Vec3b>(image.pixelOf(5.0, 3.0));
  CHECK(start == cv::Vec3b(0, 160, 0));  // green start marker
  writeMapImage(dir / "map.png", image);
  const cv::Mat back = cv::imread((dir / "map.png").string());
  CHECK(back.cols == image.bgr.cols);
  CHECK(back.rows == image.bgr.rows);
  CHECK_THROWS_WITH(writeMapImage(dir / "no-such-dir" / "map.png", image), Contains("cannot write the map image"));
  CHECK_THROWS_AS(MapImageBuilder{}.render(), std::invalid_argument);
}

TEST_CASE("map image: a huge extent coarsens the resolution to stay within max_side_px") {
  MapImageOptions options;
  options.max_side_px = 500;
  MapImageBuilder builder(options);
  builder.addScan(planar(0, 0, 0), std::vector<Eigen::Vector3f>{{1000.f, 0.f, 0.f}});
  const MapImage image = builder.render();
  CHECK(image.bgr.cols <= 500);
  CHECK(image.resolution_m == Approx(1002.0 / 500));
}

namespace {

// A chain of `n` vertices 1 m apart, each edge the true increment times a
// draw from N(0, diag(sigma_m^2 x3, sigma_rad^2 x3)), claiming information
// `claimed_scale` times the honest one; every third vertex also has a
// neighbour edge two back, honest but for a zero information along x.
tslam::graph::PoseGraph noisyChain(int n, double claimed_scale, std::mt19937& rng) {
  using namespace tslam;
  const double sigma_m = 0.02, sigma_rad = 0.004;
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto truth = [](int i) { return planar(1.0 * i, 0.1 * std::sin(0.1 * i), 2.0 * i); };
  const auto measured = [&](int from, int to) {
    geometry::Vector6d noise;
    for (int k = 0; k < 6; ++k) noise[k] = normal(rng) * (k < 3 ? sigma_m : sigma_rad);
    return Eigen::Isometry3d(truth(from).inverse() * truth(to) * geometry::expSE3(noise));
  };
  graph::Matrix6d honest = graph::Matrix6d::Zero();
  honest.diagonal() << 1 / (sigma_m * sigma_m), 1 / (sigma_m * sigma_m), 1 / (sigma_m * sigma_m),
      4 / (sigma_rad * sigma_rad), 4 / (sigma_rad * sigma_rad), 4 / (sigma_rad * sigma_rad);  // g2o: half angle
  graph::PoseGraph g;
  for (int i = 0; i < n; ++i) g.addVertex(i, truth(i), i == 0);
  for (int i = 1; i < n; ++i) {
    graph::Edge e;
    e.from = i - 1, e.to = i, e.T_from_to = measured(i - 1, i), e.information = claimed_scale * honest;
    e.kind = graph::EdgeKind::kOdometry;
    g.addEdge(e);
    if (i % 3 != 0 || i < 2) continue;
    graph::Edge nb = e;
    nb.from = i - 2, nb.T_from_to = measured(i - 2, i), nb.information = honest;
    nb.information(0, 0) = 0.0;
    nb.kind = graph::EdgeKind::kOther;
    g.addEdge(nb);
  }
  return g;
}

}  // namespace

TEST_CASE("edge consistency: an honest edge's NEES is its information's rank, an overconfident one's far above") {
  std::mt19937 rng(11);
  const auto stamp_of = [](tslam::graph::VertexId id) -> std::optional<tslam::hal::Time> {
    return timeFromSeconds(static_cast<double>(id));
  };
  const auto truth = [](tslam::hal::Time t) {
    const int i = static_cast<int>(std::lround(tslam::hal::toSeconds(t)));
    return planar(1.0 * i, 0.1 * std::sin(0.1 * i), 2.0 * i);
  };
  const auto honest = edgeConsistency(noisyChain(601, 1.0, rng), stamp_of, truth);
  REQUIRE(honest.count("sms") == 1);
  REQUIRE(honest.count("neighbour") == 1);
  CHECK(honest.count("loop") == 0);
  CHECK(honest.at("sms").edges == 600);
  CHECK(honest.at("sms").mean_rank == Approx(6.0));
  CHECK(honest.at("sms").ratio() == Approx(1.0).margin(0.15));
  // The neighbour edges carry nothing along x: rank 5, and the error there is not counted.
  CHECK(honest.at("neighbour").mean_rank == Approx(5.0));
  CHECK(honest.at("neighbour").ratio() == Approx(1.0).margin(0.25));
  // Claiming 10x the information: ten times the NEES.
  const auto overconfident = edgeConsistency(noisyChain(601, 10.0, rng), stamp_of, truth);
  CHECK(overconfident.at("sms").ratio() == Approx(10.0).margin(1.5));
  // Vertices without a stamp (an earlier segment) are not scored.
  const auto none = edgeConsistency(
      noisyChain(31, 1.0, rng), [](tslam::graph::VertexId) -> std::optional<tslam::hal::Time> { return std::nullopt; },
      truth);
  CHECK(none.empty());
}
