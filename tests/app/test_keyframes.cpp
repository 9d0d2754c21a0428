#include <catch2/catch.hpp>
#include <numbers>

#include "tslam/app/continuous_odometry.hpp"
#include "tslam/app/keyframe_selector.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/scan_to_cloud.hpp"
#include "tslam/app/trajectory_smoothing.hpp"

using namespace tslam;
using namespace tslam::app;

TEST_CASE("a keyframe is taken on distance, angle or time, whichever comes first") {
  KeyframeConfig config{1.0, 10.0, 5.0};
  KeyframeSelector selector(config);
  const Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  REQUIRE(selector.isKeyframe(hal::timeFromSeconds(0), origin));
  selector.accept(hal::timeFromSeconds(0), origin);
  CHECK_FALSE(selector.isKeyframe(hal::timeFromSeconds(1), Eigen::Isometry3d(Eigen::Translation3d(0.9, 0, 0))));
  CHECK(selector.isKeyframe(hal::timeFromSeconds(1), Eigen::Isometry3d(Eigen::Translation3d(1.0, 0, 0))));
  const Eigen::Isometry3d turned(Eigen::AngleAxisd(11 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()));
  CHECK(selector.isKeyframe(hal::timeFromSeconds(1), turned));
  CHECK(selector.isKeyframe(hal::timeFromSeconds(5), origin));
  CHECK_FALSE(selector.isKeyframe(hal::timeFromSeconds(4.9), origin));
}

TEST_CASE("a LIDAR sweep is deskewed with the motion during it") {
  // The robot moves at 1 m/s along x; a point seen at t = 0.1 s at x = 5 in
  // the lidar (= robot) frame was at x = 5.1 in the frame of the sweep start.
  hal::LidarScan scan;
  scan.stamp = hal::timeFromSeconds(10.0);
  scan.points.push_back({5.f, 0.f, 0.f, 1.f, 0, 0.0f});
  scan.points.push_back({5.f, 0.f, 0.f, 1.f, 0, 0.1f});
  scan.points.push_back({std::nanf(""), 0.f, 0.f, 1.f, 0, 0.05f});
  const PoseLookup motion = [](hal::Time t) -> std::optional<Eigen::Isometry3d> {
    return Eigen::Isometry3d(Eigen::Translation3d(hal::toSeconds(t), 0, 0));
  };
  const auto cloud = lidarToRobot(scan, Eigen::Isometry3d::Identity(), motion);
  REQUIRE(cloud.size() == 2);  // the NaN point is dropped
  CHECK(cloud.positions[0].x() == Approx(5.0));
  CHECK(cloud.positions[1].x() == Approx(5.1).margin(1e-5));
  const auto raw = lidarToRobot(scan, Eigen::Isometry3d::Identity(), PoseLookup{});
  CHECK(raw.positions[1].x() == Approx(5.0));
}

TEST_CASE("the extrinsic takes LIDAR points into the robot frame") {
  hal::LidarScan scan;
  scan.points.push_back({0.f, 2.f, 0.f, 1.f, 0, 0.f});  // 2 m along the lidar's y
  Eigen::Isometry3d T_robot_lidar = Eigen::Isometry3d::Identity();
  T_robot_lidar.translation() = Eigen::Vector3d(0.25, 0, 0.75);
  T_robot_lidar.linear() = Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto cloud = lidarToRobot(scan, T_robot_lidar, PoseLookup{});
  CHECK(cloud.positions[0].x() == Approx(2.25));  // lidar y looks forward
  CHECK(cloud.positions[0].z() == Approx(0.75));
}

TEST_CASE("an RGB-D frame is back-projected through its intrinsics, invalid frames give nothing") {
  hal::RgbdFrame frame;
  frame.intrinsics = {4, 2, 2.0, 2.0, 2.0, 1.0, 0.001};
  frame.rgb.assign(4 * 2 * 3, 0);
  frame.depth.assign(4 * 2, 0);
  frame.depth[0 * 4 + 3] = 2000;  // u = 3, v = 0, 2 m
  const auto cloud = rgbdToRobot(frame, Eigen::Isometry3d::Identity(), 1);
  REQUIRE(cloud.size() == 1);
  CHECK(cloud.positions[0].x() == Approx(1.0));   // (3-2)*2/2
  CHECK(cloud.positions[0].y() == Approx(-1.0));  // (0-1)*2/2
  CHECK(cloud.positions[0].z() == Approx(2.0));
  frame.depth.pop_back();
  CHECK(rgbdToRobot(frame, Eigen::Isometry3d::Identity(), 1).empty());
}

namespace {
estimation::PoseEstimate posterior(double t_s, const Eigen::Isometry3d& T_odom_robot, double v_m_s, double w_rad_s) {
  estimation::PoseEstimate pose;
  pose.stamp = hal::timeFromSeconds(t_s);
  pose.T_odom_robot = T_odom_robot;
  pose.v_robot = Eigen::Vector3d(v_m_s, 0, 0);
  pose.w_robot = Eigen::Vector3d(0, 0, w_rad_s);
  return pose;
}
}  // namespace

TEST_CASE("the continuous odometry follows the twist, not the posterior's jumps") {
  // 1 m/s forward, 0.1 rad/s left, posteriors every 10 ms; at t = 2 s the
  // filter's pose jumps 3 m sideways and 2 degrees (a correction reaching back).
  ContinuousOdometry motion;
  CHECK_FALSE(motion.poseAt(hal::timeFromSeconds(0)));
  const Eigen::Isometry3d jump =
      Eigen::Translation3d(0, 3, 0) * Eigen::AngleAxisd(2 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ());
  for (int i = 0; i <= 400; ++i) {
    const double t = i * 0.01;
    Eigen::Isometry3d T_odom_robot(Eigen::AngleAxisd(0.1 * t, Eigen::Vector3d::UnitZ()));
    T_odom_robot.translation() = Eigen::Vector3d(std::sin(0.1 * t), 1 - std::cos(0.1 * t), 0) / 0.1;
    motion.add(posterior(t, t >= 2.0 ? jump * T_odom_robot : T_odom_robot, 1.0, 0.1));
  }
  const auto at1 = motion.poseAt(hal::timeFromSeconds(1.0));
  const auto at3 = motion.poseAt(hal::timeFromSeconds(3.0));
  REQUIRE(at1);
  REQUIRE(at3);
  // Over 2 s on the arc of radius 10 m: 0.2 rad turned, chord 2 m, jump or not.
  const Eigen::Isometry3d increment = at1->inverse() * *at3;
  CHECK(Eigen::AngleAxisd(increment.linear()).angle() == Approx(0.2).margin(1e-6));
  CHECK(increment.translation().norm() == Approx(20 * std::sin(0.1)).margin(1e-4));
  // Between posteriors: the pose advances with the twist.
  const auto mid = motion.poseAt(hal::timeFromSeconds(1.005));
  REQUIRE(mid);
  CHECK((at1->inverse() * *mid).translation().x() == Approx(0.005).margin(1e-6));
  // Older and non-increasing posteriors are ignored; a short prediction past the newest only.
  motion.add(posterior(3.5, Eigen::Isometry3d::Identity(), 0, 0));
  CHECK((motion.poseAt(hal::timeFromSeconds(3.0))->translation() - at3->translation()).norm() < 1e-12);
  CHECK(motion.poseAt(hal::timeFromSeconds(4.05)));
  CHECK_FALSE(motion.poseAt(hal::timeFromSeconds(4.2)));
}

TEST_CASE("the continuous odometry on odometry poses passes through each one and turns along the geodesic between") {
  // A base that spins 0.8 rad in 0.2 s while creeping 5 cm, then drives 1 m straight.
  ContinuousOdometry motion;
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d b(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()));
  b.translation() = Eigen::Vector3d(0.05, 0, 0);
  const Eigen::Isometry3d c = b * Eigen::Translation3d(1, 0, 0);
  motion.addPose(hal::timeFromSeconds(10.0), a);
  motion.addPose(hal::timeFromSeconds(10.2), b);
  motion.addPose(hal::timeFromSeconds(10.2), c);  // same stamp: ignored
  motion.addPose(hal::timeFromSeconds(11.2), c);
  CHECK((motion.poseAt(hal::timeFromSeconds(10.2))->matrix() - b.matrix()).norm() < 1e-9);
  CHECK((motion.poseAt(hal::timeFromSeconds(11.2))->matrix() - c.matrix()).norm() < 1e-9);
  // Halfway through the spin: half the turn.
  const auto mid = motion.poseAt(hal::timeFromSeconds(10.1));
  REQUIRE(mid);
  CHECK(Eigen::AngleAxisd(mid->linear()).angle() == Approx(0.4).margin(1e-9));
  // Past the newest: the last interval's twist (1 m/s ahead), briefly.
  const auto ahead = motion.poseAt(hal::timeFromSeconds(11.25));
  REQUIRE(ahead);
  CHECK((c.inverse() * *ahead).translation().x() == Approx(0.05).margin(1e-9));
  CHECK_FALSE(motion.poseAt(hal::timeFromSeconds(11.5)));
}

TEST_CASE("the continuous odometry keeps only its window") {
  ContinuousOdometry motion(1.0);
  for (int i = 0; i <= 300; ++i) motion.add(posterior(i * 0.01, Eigen::Isometry3d::Identity(), 1.0, 0.0));
  CHECK_FALSE(motion.poseAt(hal::timeFromSeconds(1.5)));
  CHECK(motion.poseAt(hal::timeFromSeconds(2.5)));
}

TEST_CASE("rule (g): the smoothing spline removes jitter and keeps a straight line") {
  // 1 m/s along x with +-5 cm alternating lateral jitter, a pose every 0.5 s.
  eval::Trajectory noisy, line;
  for (int i = 0; i < 60; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.5 * i, 0, 0);
    line.push_back({hal::timeFromSeconds(0.5 * i), T});
    T.translation().y() = (i % 2 ? 0.05 : -0.05);
    noisy.push_back({hal::timeFromSeconds(0.5 * i), T});
  }
  const auto smoothed = smoothPositions(noisy, 1.0);
  REQUIRE(smoothed.size() == noisy.size());
  double worst_noisy = 0, worst_smoothed = 0;
  for (std::size_t i = 5; i + 5 < noisy.size(); ++i) {
    worst_noisy = std::max(worst_noisy, std::abs(noisy[i].T_world_robot.translation().y()));
    worst_smoothed = std::max(worst_smoothed, std::abs(smoothed[i].T_world_robot.translation().y()));
    CHECK(smoothed[i].T_world_robot.translation().x() == Approx(0.5 * static_cast<double>(i)).margin(1e-6));
  }
  CHECK(worst_smoothed < 0.1 * worst_noisy);
  // A straight line has no curvature to trade: it comes back as it went in.
  const auto same = smoothPositions(line, 10.0);
  for (std::size_t i = 0; i < line.size(); ++i)
    CHECK((same[i].T_world_robot.translation() - line[i].T_world_robot.translation()).norm() < 1e-9);
  // Weight 0 is off; repeated stamps are refused.
  CHECK(smoothPositions(noisy, 0.0)[3].T_world_robot.translation().y() == noisy[3].T_world_robot.translation().y());
  eval::Trajectory repeated = line;
  repeated[2].stamp = repeated[1].stamp;
  CHECK_THROWS_AS(smoothPositions(repeated, 1.0), std::invalid_argument);
}

namespace {

Eigen::Isometry3d poseYprDeg(double yaw, double pitch, double roll) {
  const double d = std::numbers::pi / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(120.0, -40.0, 1.5);
  T.linear() =
      (Eigen::AngleAxisd(yaw * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch * d, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll * d, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return T;
}

// chi2 of one attitude prior on one vertex at T_world_vertex.
double priorChi2(const graph::AttitudePrior& prior, const Eigen::Isometry3d& T_world_vertex) {
  graph::PoseGraph g;
  g.addVertex(prior.vertex, T_world_vertex);
  g.addAttitudePrior(prior);
  return g.chi2();
}

}  // namespace

TEST_CASE("the gravity factor holds roll and pitch only, whatever the EKF's heading drift") {
  // The vertex is tilted as the EKF says (0.3 deg pitch, 0.35 deg roll), but
  // the EKF's heading has drifted 7 deg from the graph's.
  const Eigen::Isometry3d T_world_vertex = poseYprDeg(40.0, 0.3, 0.35);
  const Eigen::Isometry3d T_world_ekf = poseYprDeg(33.0, 0.3, 0.35);
  const double floor_rad = 0.1 * std::numbers::pi / 180.0;
  const graph::AttitudePrior prior = gravityPrior(3, T_world_ekf, Matrix6d::Zero(), floor_rad);
  CHECK(prior.vertex == 3);
  CHECK(prior.information(0, 0) == Approx(1.0 / (floor_rad * floor_rad)));
  CHECK(priorChi2(prior, T_world_vertex) < 1e-12);
  // A real tilt difference is still seen, at the floor's sigma...
  CHECK(priorChi2(prior, poseYprDeg(40.0, 0.4, 0.35)) == Approx(1.0).epsilon(0.01));
  CHECK(priorChi2(prior, poseYprDeg(-100.0, 0.3, 0.25)) == Approx(1.0).epsilon(0.01));
  // ...and the EKF's own attitude variance widens it.
  Matrix6d covariance = Matrix6d::Zero();
  covariance.diagonal().tail<3>().setConstant(floor_rad * floor_rad);
  const graph::AttitudePrior wider = gravityPrior(3, T_world_ekf, covariance, floor_rad);
  CHECK(priorChi2(wider, poseYprDeg(40.0, 0.4, 0.35)) == Approx(0.5).epsilon(0.01));
}
