// Visual odometry on rendered RGB-D frames with a known camera motion between
// them: a textured corridor rendered here, and the simulator's ring tunnel.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tslam/geometry/rotation.hpp"
#include "tslam/estimation/visual_odometry.hpp"
#include "tslam/hal/sim/simulator.hpp"

using namespace tslam;
using namespace tslam::estimation;
using Catch::Contains;

namespace {

hal::CameraIntrinsics intrinsics() {
  hal::CameraIntrinsics K;
  K.width = 320;
  K.height = 240;
  K.fx = K.fy = 250.0;
  K.cx = 159.5;
  K.cy = 119.5;
  K.depth_scale_m = 0.001;
  return K;
}

// Grey level of a wall point: blocky texture on two scales (concrete with
// posters), or a plain painted wall.
double albedo(double a, double b, bool textured) {
  if (!textured) return 128.0;
  auto cell = [](double x, double y, double size) {
    const auto i = static_cast<std::int64_t>(std::floor(x / size)), j = static_cast<std::int64_t>(std::floor(y / size));
    std::uint64_t h = static_cast<std::uint64_t>(i * 73856093) ^ static_cast<std::uint64_t>(j * 19349663);
    h = (h ^ (h >> 13)) * 0x5bd1e995ULL;
    return static_cast<double>((h >> 7) % 256);
  };
  return 0.6 * cell(a, b, 0.23) + 0.4 * cell(a + 0.05, b + 0.11, 0.07);
}

// Ray cast of a corridor |x| <= 1.5, -1.2 <= y <= 0.8 (y down), z <= 6 (end wall).
std::pair<double, double> castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, bool textured) {
  double best = 1e9, grey = 0.0;
  auto plane = [&](int axis, double at, int ua, int ub) {
    if (std::abs(dir[axis]) < 1e-9) return;
    const double s = (at - origin[axis]) / dir[axis];
    if (s <= 0 || s >= best) return;
    const Eigen::Vector3d p = origin + s * dir;
    best = s;
    grey = albedo(p[ua], p[ub], textured);
  };
  plane(2, 6.0, 0, 1);
  plane(0, -1.5, 2, 1);
  plane(0, 1.5, 2, 1);
  plane(1, 0.8, 0, 2);
  plane(1, -1.2, 0, 2);
  return {best, grey};
}

// Renders colour (2x2 supersampled) and depth along the optical axis.
hal::RgbdFrame render(const Eigen::Isometry3d& T_world_camera, double t_s, bool textured = true) {
  hal::RgbdFrame f;
  f.stamp = hal::timeFromSeconds(t_s);
  f.intrinsics = intrinsics();
  const auto& K = f.intrinsics;
  f.rgb.resize(static_cast<std::size_t>(3 * K.width * K.height));
  f.depth.resize(static_cast<std::size_t>(K.width * K.height));
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Eigen::Vector3d o = T_world_camera.translation();
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      double grey = 0.0;
      for (double du : {-0.25, 0.25})
        for (double dv : {-0.25, 0.25})
          grey += 0.25 *
                  castRay(o, R * Eigen::Vector3d((u + du - K.cx) / K.fx, (v + dv - K.cy) / K.fy, 1.0), textured).second;
      const Eigen::Vector3d ray((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const double z = castRay(o, R * ray, textured).first;  // ray has unit z: s is the depth
      const auto i = static_cast<std::size_t>(v * K.width + u);
      const auto g = static_cast<std::uint8_t>(std::lround(std::clamp(grey, 0.0, 255.0)));
      f.rgb[3 * i] = f.rgb[3 * i + 1] = f.rgb[3 * i + 2] = g;
      f.depth[i] = static_cast<std::uint16_t>(std::lround(z / K.depth_scale_m));
    }
  }
  return f;
}

Eigen::Isometry3d motion(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  T.linear() = geometry::rotationFromRpy(roll, pitch, yaw);
  return T;
}

constexpr double kDeg = 3.14159265358979 / 180.0;

}  // namespace

TEST_CASE("VO recovers known camera motions within a few millimetres and a tenth of a degree") {
  const Eigen::Isometry3d T_world_c1 = motion(0.1, -0.1, 0.0, 0.0, 0.0, 0.0);
  const std::vector<Eigen::Isometry3d> motions{
      motion(0.0, 0.0, 0.15, 0.0, 0.0, 0.0),                             // 1.5 m/s at 10 Hz, straight
      motion(0.02, 0.0, 0.1, 0.0, 1.0 * kDeg, 0.0),                      // turning (camera y is down)
      motion(-0.01, 0.015, 0.05, 0.5 * kDeg, -0.3 * kDeg, 0.4 * kDeg)};  // a bump
  for (const auto& T_c1_c2 : motions) {
    VisualOdometry vo{VoConfig{}};
    REQUIRE_FALSE(vo.process(render(T_world_c1, 0.0)).increment);  // reference frame
    const VoResult r = vo.process(render(T_world_c1 * T_c1_c2, 0.1));
    INFO(r.reason << " matches " << r.matches << " inliers " << r.inliers << " rms " << r.rms_error_px);
    REQUIRE(r.increment);
    CHECK(r.inliers >= VoConfig{}.min_inliers);
    CHECK(r.increment->stamp_from == hal::timeFromSeconds(0.0));
    CHECK(r.increment->stamp == hal::timeFromSeconds(0.1));
    const Vector6d error = geometry::logSE3(T_c1_c2.inverse() * r.increment->T_from_to_camera);
    INFO("translation error " << error.head<3>().norm() << " m, rotation error " << error.tail<3>().norm() / kDeg
                              << " deg, inliers " << r.inliers);
    CHECK(error.head<3>().norm() < 0.005);
    CHECK(error.tail<3>().norm() < 0.1 * kDeg);
    // The covariance is positive definite and not wildly overconfident.
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(r.increment->covariance);
    CHECK(eig.eigenvalues().minCoeff() > 0);
    CHECK(error.dot(r.increment->covariance.ldlt().solve(error)) < 40.0);
  }
}

TEST_CASE("VO abstains on a texture-poor wall and on invalid frames") {
  VisualOdometry vo{VoConfig{}};
  const Eigen::Isometry3d T_world_c1 = Eigen::Isometry3d::Identity();
  vo.process(render(T_world_c1, 0.0, false));
  const VoResult r = vo.process(render(T_world_c1 * motion(0, 0, 0.1, 0, 0, 0), 0.1, false));
  CHECK_FALSE(r.increment);
  CHECK_THAT(r.reason, Contains("texture-poor"));

  hal::RgbdFrame broken = render(T_world_c1, 0.2);
  broken.depth.pop_back();
  const VoResult bad = vo.process(broken);
  CHECK_FALSE(bad.increment);
  CHECK_THAT(bad.reason, Contains("invalid frame"));
  // The invalid frame dropped the reference: the next frame starts again.
  CHECK_THAT(vo.process(render(T_world_c1, 0.3)).reason, Contains("first frame"));
  hal::RgbdFrame same_time = render(T_world_c1, 0.3);
  CHECK_THAT(vo.process(same_time).reason, Contains("zero-length interval"));
}

TEST_CASE("VO on the simulator's RGB-D frames: millimetres per frame and an honest covariance") {
  hal::sim::SimConfig config;  // the ring tunnel, D415-like depth noise, pixel noise, no anti-aliasing
  config.lidar.enabled = false;
  config.duration_s = 700.0;
  const hal::sim::Simulator sim(config);
  constexpr int kPairs = 24;
  std::vector<double> translation_mm, rotation_deg;
  double nees_sum = 0.0;
  for (int i = 0; i < kPairs; ++i) {
    const double t = 20.0 + 27.7 * i;  // spread along the route, driving or stopped
    const hal::Time a = hal::timeFromSeconds(t), b = hal::timeFromSeconds(t + 0.1);
    VisualOdometry vo{VoConfig{}};
    vo.process(sim.renderCamera(a));
    const VoResult r = vo.process(sim.renderCamera(b));
    INFO("t " << t << ": " << r.reason);
    REQUIRE(r.increment);
    const Eigen::Isometry3d T_c1_c2 =
        (sim.T_world_robot(a) * sim.T_robot_camera()).inverse() * sim.T_world_robot(b) * sim.T_robot_camera();
    const Vector6d error = geometry::logSE3(T_c1_c2.inverse() * r.increment->T_from_to_camera);
    translation_mm.push_back(1e3 * error.head<3>().norm());
    rotation_deg.push_back(error.tail<3>().norm() / kDeg);
    nees_sum += error.dot(r.increment->covariance.ldlt().solve(error));
  }
  std::sort(translation_mm.begin(), translation_mm.end());
  std::sort(rotation_deg.begin(), rotation_deg.end());
  INFO("median " << translation_mm[kPairs / 2] << " mm, " << rotation_deg[kPairs / 2] << " deg; worst "
                 << translation_mm.back() << " mm, " << rotation_deg.back() << " deg; mean NEES " << nees_sum / kPairs);
  CHECK(translation_mm[kPairs / 2] < 6.0);
  CHECK(rotation_deg[kPairs / 2] < 0.07);
  CHECK(translation_mm.back() < 20.0);
  CHECK(rotation_deg.back() < 0.2);
  // The mean of 24 chi-square(6) values exceeds 8.4 with probability ~0.1 %.
  CHECK(nees_sum / kPairs < 8.4);
}
