#include <catch2/catch.hpp>
#include <numbers>

#include "tslam/app/keyframe_selector.hpp"
#include "tslam/app/scan_to_cloud.hpp"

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

TEST_CASE("an RGB-D frame is back-projected through its intrinsics; invalid frames give nothing") {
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
