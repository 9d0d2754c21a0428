#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "tslam/app/door_anchoring.hpp"
#include "tslam/app/door_detector.hpp"

using namespace tslam::app;

namespace {

constexpr double kHalfTunnel = 2.0;

// A straight corridor along robot x (walls at y = +-2 m, floor z = 0, ceiling
// 3 m) seen from the robot at y = offset, sampled on a grid; optionally a
// door wall at x = door_x with a 2 m x 2.3 m opening centred on the axis.
std::vector<Eigen::Vector3f> corridor(double robot_y, std::optional<double> door_x, bool cabinet = false) {
  std::vector<Eigen::Vector3f> points;
  const double far = door_x ? *door_x : 30.0;
  for (double x = 0.5; x < far; x += 0.1)
    for (double z = 0.0; z <= 3.0; z += 0.1) {
      points.emplace_back(x, kHalfTunnel - robot_y, z);
      points.emplace_back(x, -kHalfTunnel - robot_y, z);
    }
  if (door_x)
    for (double y = -kHalfTunnel; y <= kHalfTunnel; y += 0.05)
      for (double z = 0.0; z <= 3.0; z += 0.1)
        if (std::abs(y) > 1.0 || z > 2.3) points.emplace_back(*door_x, y - robot_y, z);
  if (cabinet)  // a magnet's end face: only on one side
    for (double y = 1.2; y <= 2.0; y += 0.05)
      for (double z = 0.3; z <= 1.5; z += 0.1) points.emplace_back(8.0, y - robot_y, z);
  return points;
}

}  // namespace

TEST_CASE("a door wall ahead is detected at its range, with the opening's centre") {
  DoorConfig config;
  const auto obs = detectDoor(corridor(-0.3, 9.0), config);
  REQUIRE(obs);
  CHECK(obs->range_m == Approx(9.0).margin(0.1));
  CHECK(obs->lateral_m == Approx(0.3).margin(0.1));
  CHECK(std::abs(obs->yaw_rad) < 0.02);
  CHECK(obs->T_robot_door.translation().x() == Approx(9.0).margin(0.1));
}

TEST_CASE("an open corridor, or a one-sided cabinet face, is not a door") {
  DoorConfig config;
  CHECK_FALSE(detectDoor(corridor(0.0, std::nullopt), config));
  CHECK_FALSE(detectDoor(corridor(0.0, std::nullopt, true), config));
  CHECK_FALSE(detectDoor({}, config));
}

TEST_CASE("a door beyond the search range is not reported") {
  DoorConfig config;
  config.max_range_m = 8.0;
  CHECK_FALSE(detectDoor(corridor(0.0, 12.0), config));
}

namespace {

DoorObservation observationAt(double range) {
  DoorObservation obs;
  obs.range_m = range;
  obs.T_robot_door = Eigen::Isometry3d(Eigen::Translation3d(range, 0, 0));
  return obs;
}

Eigen::Isometry3d robotAt(double x) { return Eigen::Isometry3d(Eigen::Translation3d(x, 0, 0)); }

std::vector<KnownDoor> doorsAt(std::initializer_list<double> xs) {
  std::vector<KnownDoor> doors;
  int i = 0;
  for (double x : xs) doors.push_back({"door-" + std::to_string(++i), robotAt(x), 0.4, 0.0, 0.0});
  return doors;
}

}  // namespace

TEST_CASE("a true door is confirmed over consecutive keyframes and anchors the true pose") {
  DoorConfig config;
  DoorAnchoring anchoring(doorsAt({100.0, 500.0}), config);
  // The robot believes it is 2 m further than it is (drift): truth x = 90, 91.
  CHECK_FALSE(anchoring.update(observationAt(10.0 - 0.2), robotAt(92.0)));
  const auto anchor = anchoring.update(observationAt(9.0 - 0.2), robotAt(93.0));
  REQUIRE(anchor);
  CHECK(anchor->door_id == "door-1");
  // Known door at 100, face 0.2 m before its mid-plane, seen 8.8 m ahead: the robot is at 91.
  CHECK(anchor->T_world_robot.translation().x() == Approx(91.0).margin(1e-9));
  CHECK(anchor->information(0, 0) == Approx(1 / (config.sigma_along_m * config.sigma_along_m)));
  CHECK(anchoring.stats().anchored == 1);
  // Seen again afterwards: not anchored twice.
  CHECK_FALSE(anchoring.update(observationAt(7.8), robotAt(94.0)));
  CHECK(anchoring.stats().anchored == 1);
}

TEST_CASE("a false detection far from every known door is rejected and never anchors") {
  DoorConfig config;
  DoorAnchoring anchoring(doorsAt({100.0}), config);
  for (double x = 300; x < 305; x += 1) CHECK_FALSE(anchoring.update(observationAt(8.0), robotAt(x)));
  CHECK(anchoring.stats().rejected == 5);
  CHECK(anchoring.stats().anchored == 0);
}

TEST_CASE("a detection about as close to two known doors is ambiguous and rejected") {
  DoorConfig config;
  DoorAnchoring anchoring(doorsAt({100.0, 160.0}), config);
  // Seen at 130..131: 30 m from both doors, within the gate of each.
  for (double x = 122; x < 124; x += 1) CHECK_FALSE(anchoring.update(observationAt(8.0), robotAt(x)));
  CHECK(anchoring.stats().rejected == 2);
  // Near the first door the association is clear again.
  CHECK_FALSE(anchoring.update(observationAt(8.0), robotAt(95.0)));
  CHECK(anchoring.stats().associated == 1);
}

TEST_CASE("inconsistent detections near a known door are not confirmed") {
  DoorConfig config;
  DoorAnchoring anchoring(doorsAt({100.0}), config);
  CHECK_FALSE(anchoring.update(observationAt(10.0), robotAt(90.0)));
  CHECK_FALSE(anchoring.update(observationAt(6.0), robotAt(91.0)));  // the wall jumped 3 m: not the same thing
  CHECK(anchoring.stats().anchored == 0);
}

TEST_CASE("a known door passed without a detection is counted as missed") {
  DoorConfig config;
  DoorAnchoring anchoring(doorsAt({100.0}), config);
  for (double x = 90; x <= 110; x += 1) anchoring.update(std::nullopt, robotAt(x));
  CHECK(anchoring.stats().missed == 1);
  CHECK(anchoring.stats().detections == 0);
}

TEST_CASE("a door seen while driving the other way anchors with the frame turned round") {
  DoorConfig config;
  DoorAnchoring anchoring(doorsAt({100.0}), config);
  const Eigen::Isometry3d backwards(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()));
  auto robot = [&](double x) { return Eigen::Isometry3d(Eigen::Translation3d(x, 0, 0)) * backwards; };
  CHECK_FALSE(anchoring.update(observationAt(9.8), robot(110.0)));
  const auto anchor = anchoring.update(observationAt(8.8), robot(109.0));
  REQUIRE(anchor);
  CHECK(anchor->T_world_robot.translation().x() == Approx(109.0).margin(1e-9));
  CHECK(anchor->T_world_robot.linear().col(0).x() == Approx(-1.0));
}
